# The documentation site: `make docs` builds it into site/ (offline: no fonts, scripts or
# inventories fetched); tests/test_docs.py builds it with --strict and checks every link.
site_name: dominfer
site_description: Planning domains for task and motion planning, inferred from demonstrations
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  font: false  # the system's fonts: nothing is fetched from a font service
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Your own recordings: recordings.md
  - Architecture: architecture.md
  - Formats: formats.md
  - Vocabulary: vocabulary.md
  - Conventions: conventions.md
  - Contributing: contributing.md
  - API reference:
      - Ingest: reference/ingest.md
      - Scene files and checks: reference/scene.md
      - Inference: reference/inference.md
      - Layouts and tables: reference/layout.md
      - Plugins: reference/plugins.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
validation:
  links:
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            filters: ["!^_"]
            heading_level: 2
