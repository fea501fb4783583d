site_name: feedback-ik
site_description: Inverse kinematics solved online as a feedback control loop, on Pinocchio.
repo_name: feedback-ik
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide: guide.md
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
  - tables
  - toc:
      permalink: true
