"""An identification method from outside driveby: the contact-point pair.

Each of two connected vehicles of one model (``spacing`` apart, rear first) gives its
contact-point response (Y.B. Yang, B. Zhang, Y. Qian, Y. Wu, "Contact-point response for
modal identification of bridges by a moving test vehicle", International Journal of
Structural Stability and Dynamics 18(5), 1850073, 2018): the vehicle's own frequency
removed from its body record by its equation of motion. The two are then synchronised by
position and subtracted, as the paper's Section 7 does with the body records (Y.B. Yang,
Y.C. Li, K.C. Chang, Interaction and Multiscale Mechanics 5(4), 347-368, 2012), so that
the roughness, common to both at one place, cancels. driveby's built-in methods are the
body pair (``pair``) and one vehicle's contact point (``contact``); this one is both.

Installed (``pip install .``), it is found through the entry point group
``driveby.methods``; without installing, a campaign file or ``driveby identify --method``
names it as ``"driveby_contact_pair:METHOD"``. It uses driveby's public API only.
"""

from __future__ import annotations

from driveby import InputError
from driveby.analysis import Measurement, Method, contact_point_acceleration, subtract_records


def contact_pair_record(crossing: Measurement):
    """(time, acceleration): the rear contact point's response minus the front's, by
    position, on the bridge."""
    if crossing.vehicle is None:
        raise InputError("the contact-point pair needs the vehicle's parameters.")
    (tr, ar, xr), (tf, af, xf) = crossing.connected(2)
    rear = contact_point_acceleration(tr, ar, crossing.vehicle)
    front = contact_point_acceleration(tf, af, crossing.vehicle)
    pair = subtract_records(tr, xr, rear, tf, xf, front, window=(0.0, crossing.bridge_length))
    return pair.time, pair.acceleration


#: The method: two connected vehicles, their parameters, judged against the pair's
#: coupled frequencies.
METHOD = Method("contact_pair", "contact-point pair",
                "two identical vehicles' records and their parameters (mass, stiffness, "
                "damping)", "pair", contact_pair_record, vehicles=2, vehicle_model=True)
