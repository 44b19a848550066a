site_name: rwd-env
site_description: Simulator and learning stack for a remotely wire-driven walking robot
repo_name: rwd-env
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The robot and its model: robot.md
  - Environments:
      - "RemoteWireDrive-v0 (floor)": envs/floor.md
      - "RemoteWireDriveMidair-v0": envs/midair.md
  - Training: training.md
  - The floor bound: bound.md
  - The real robot: real-robot.md
  - Steering: steering.md
  - Designing the robot: design.md
  - Results: results.md
  - Scaling: scaling.md
  - Contributing: contributing.md
  - API reference: api.md
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
            heading_level: 3
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
