site_name: feedback-ik
site_description: Inverse kinematics solved online as a feedback control loop, on Pinocchio.
repo_name: feedback-ik
docs_dir: docs
site_dir: site
strict: true
validation:
  anchors: warn
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Robots and URDFs: guide/robots.md
      - Tasks and the stack: guide/tasks.md
      - Feedback laws: guide/laws.md
      - Joint maps: guide/maps.md
      - Trajectories: guide/trajectories.md
      - The online controller: guide/controller.md
      - The pose solve: guide/solve.md
      - Constraints: guide/constraints.md
      - Closed chains: guide/closed_chains.md
      - Collisions: guide/collisions.md
      - Reach maps and base placement: guide/reach.md
      - Seeing a run: guide/viewer.md
      - The command line: guide/cli.md
      - Errors and warnings: guide/errors.md
  - The method: method.md
  - Measured results: results.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: google
            show_source: false
            members_order: source
markdown_extensions:
  - admonition
  - pymdownx.highlight
  - pymdownx.superfences
  - tables
  - toc:
      permalink: true
