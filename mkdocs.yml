site_name: driveby
site_description: Drive-by bridge monitoring - VBI simulation and identification of bridge frequencies
docs_dir: docs
site_dir: build/site
strict: true
nav:
  - Home: index.md
  - Conventions and deviations: conventions.md
  - Theory (equations to functions): theory.md
  - Identification and the two-vehicle method: identification.md
  - Sweeps and Monte Carlo: sweeps.md
  - Campaigns and damage detection: campaigns.md
  - Verification: verification.md
  - Files (one grammar, key reference): files.md
  - Command line, outputs and bad input: command-line.md
  - Architecture (where a change goes): architecture.md
  - API reference: api.md
hooks:
  - docs/hooks/keys.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
exclude_docs: |
  hooks/
  sweep-paper-preset/
  sweep-realistic/
  examples/
