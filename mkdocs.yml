site_name: kbtool
site_description: Declarative robot world knowledge and the toolchain that uses it.
repo_url: https://github.com/kbtool/kbtool
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
nav:
  - Home: index.md
  - Library use: library.md
  - API reference:
      - kbtool (public API): api/kbtool.md
      - tasks: api/tasks.md
      - knowledge: api/knowledge.md
      - sensors: api/sensors.md
      - scene: api/scene.md
      - vision: api/vision.md
      - planning: api/planning.md
      - render: api/render.md
      - evaluation: api/evaluation.md
      - reports: api/reports.md
      - viewer: api/viewer.md
      - geometry: api/geometry.md
      - io and errors: api/io.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
