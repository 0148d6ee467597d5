site_name: shipland
site_description: >-
  Vision-based autonomous landing of an unmanned helicopter on a moving ship: constrained IBVS,
  simulation, Monte Carlo.
docs_dir: docs
site_dir: site
# the generated parts of the pages (tables, the CLI and API references) are written into the
# Markdown by `python docs/hooks.py --write`; the hook fills them again at build time
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The method: method.md
  - Architecture: architecture.md
  - Paper corrections: paper-corrections.md
  - Profiles and ablation: profiles.md
  - Your own controller: controller.md
  - Results: results.md
  - File formats: file-formats.md
  - Command line: cli.md
  - Python API: api.md
  - Changelog: changelog.md

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format

plugins:
  - search
