# The documentation site: `make docs` builds it strictly into build/site; `.venv/bin/mkdocs
# serve` serves it with live reload. The CLI reference (cli.md) and the file formats
# (formats.md) are generated at build time by docs/hooks/reference.py; the Python API is read
# from the docstrings by mkdocstrings.
site_name: hsplan
site_description: Harmonious sampling for mobile manipulation planning (Kang, Kim and Yoon, IROS 2019)
site_dir: build/site
docs_dir: docs
strict: true

nav:
  - Home: index.md
  - The method: method.md
  - Architecture: architecture.md
  - Command line:
      - Using the commands: commands.md
      - CLI reference: cli.md
  - Inputs and formats:
      - Scenes: scenes.md
      - Real worlds: worlds.md
      - Robots: robots.md
      - File formats: formats.md
  - Planning:
      - Planners: planners.md
      - Goal regions, tasks, roadmaps: tasks.md
      - From path to motion: motion.md
      - 3D replays: replays.md
      - Collision checking: collision.md
      - Input limits: limits.md
  - Python API: api.md
  - Benchmarks:
      - "Benches: hsplan bench": bench.md
      - Measured figures: benchmarks.md
  - Design decisions: design.md

# Broken links, missing anchors and unresolved cross-references are warnings, and `strict`
# turns every warning into a failed build.
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

exclude_docs: |
  hooks/

hooks:
  - docs/hooks/reference.py

watch:
  - hsplan
  - docs/hooks

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - toc.follow
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            # hsplan's docstrings are prose with Sphinx roles (rewritten into cross-references
            # by docs/hooks/griffe_roles.py) and, in hsplan.api, Google-style sections.
            docstring_style: google
            # Real docstring errors (a documented parameter the signature lacks) fail the
            # build; a missing type does not, the signature's annotation is shown instead.
            docstring_options:
              ignore_init_summary: true
              returns_multiple_items: false
              warn_unknown_params: true
              warn_missing_types: false
            extensions:
              - griffe_sphinx
              - griffe_pydantic:
                  schema: false
              - docs/hooks/griffe_roles.py:SphinxRoles
            filters: ["!^_", "!^model_config$", "!^model_post_init$"]
            members_order: source
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            show_if_no_docstring: true
            show_bases: true
