site_name: solar_gp
site_description: SOLAR-GP (Wilcox & Yip, RA-L 2020) on GPy, with streaming sparse GPs, a numpy predictor and a parallel runtime
docs_dir: docs
strict: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Usage: usage.md
  - Command line: cli.md
  - Maths: maths.md
  - Design: design.md
  - Experiments: experiments.md
  - Benchmarks: benchmarks.md
  - Scenario suite: scenarios.md
  - Choices and defaults: choices.md
  - Training: training.md
  - Runtime: runtime.md
  - File format: file-format.md
  - Results and runs: results.md
  - ROS 2: ros.md
  - API:
      - "solar_gp.gp": api/gp.md
      - "solar_gp.local": api/local.md
      - "solar_gp.baselines, encoding, metrics": api/baselines.md
      - "solar_gp.robots": api/robots.md
      - "solar_gp.teleop": api/teleop.md
      - "solar_gp.experiment": api/experiment.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
