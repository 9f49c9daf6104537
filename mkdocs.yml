# The documentation site: `mkdocs build --strict` (scripts/test runs it) writes it to site/
# (git-ignored); `mkdocs serve` previews it. Needs the `docs` extra of pyproject.toml and
# nothing built: the API reference is read from the sources (and python/uavtrack/_core.pyi).
site_name: uavtrack
site_description: >-
  Optimal roll-command policies for vision-based target tracking with a small UAV
  (Quintero & Hespanha), solved in Rust, verified and exported from Python.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  /_ext/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
hooks:
  - docs/_ext/hooks.py
watch:
  - python/uavtrack
  - embedded_export/FORMAT.md
  - embedded_export/README.md

theme:
  name: material
  font: false            # system fonts: the site makes no request outside itself
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - navigation.indexes
    - toc.follow
    - toc.integrate       # the page's contents in the left column: wide tables and code get the width
    - search.highlight
    - content.code.copy
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      primary: indigo
      toggle: {icon: material/weather-night, name: Dark mode}
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      primary: indigo
      toggle: {icon: material/weather-sunny, name: Light mode}

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.betterem     # μ*, γ*, κ* are symbols, not the start of an emphasis
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [!relative $config_dir]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            allow_inspection: false        # read the sources statically, import nothing
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles
            docstring_style: google
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            merge_init_into_class: true    # a class's signature is its constructor's (dataclass fields)
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            filters: ["!^_"]
            heading_level: 1

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Configs: configs.md
      - Solving and querying: solving.md
      - The models: models.md
      - Your own vehicle: own-vehicle.md
      - SUMO traffic: sumo.md
      - Closed-loop evaluation: evaluation.md
      - Vision in the loop: vision.md
      - JSBSim in the loop: jsbsim.md
      - Design search: design.md
      - Figures: figures.md
  - On the aircraft:
      - Exporting and the C ABI: export.md
      - Binary format (FORMAT.md): format.md
  - Performance: performance.md
  - Architecture: architecture.md
  - API reference:
      - reference/index.md
      - uavtrack: reference/uavtrack.md
      - uavtrack.config: reference/config.md
      - uavtrack.model: reference/model.md
      - uavtrack.policy: reference/policy.md
      - uavtrack.solver: reference/solver.md
      - uavtrack.verify: reference/verify.md
      - uavtrack.sim: reference/sim.md
      - uavtrack.evaluate: reference/evaluate.md
      - uavtrack.identify: reference/identify.md
      - uavtrack.plots: reference/plots.md
      - uavtrack.design_search: reference/design.md
      - uavtrack.exceptions: reference/exceptions.md
      - uavtrack._core: reference/core.md
