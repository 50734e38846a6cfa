site_name: kbtool
site_description: Declarative robot world knowledge and the toolchain that uses it.
repo_url: https://github.com/kbtool/kbtool
docs_dir: docs
site_dir: site
strict: true
validation:
  anchors: warn
  unrecognized_links: warn
theme:
  name: mkdocs
exclude_docs: |
  hooks/
  *.py
hooks:
  - docs/hooks/reference.py
markdown_extensions:
  - attr_list
  - tables
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Tutorials:
      - A first walk through the kitchen: tutorial/index.md
      - Your own object: tutorial/own-object.md
  - How-to guides:
      - Overview: howto/index.md
      - "Inputs: image folders": howto/image-folders.md
      - "Inputs: ROS bags": howto/ros-bags.md
      - "Inputs: BOP datasets": howto/bop.md
      - "Inputs: calibrations": howto/calibrations.md
      - "Inputs: range scans and the global start": howto/range-scans.md
      - "Inputs: choosing frames, in-memory frames": howto/frames.md
      - Recognise objects: howto/recognize.md
      - "Recognise objects: why a result is not confident": howto/confidence.md
      - Learn colour histograms: howto/histograms.md
      - "Knowledge: open vessels (cups, glasses, bowls)": howto/open-vessels.md
      - Render test sets: howto/render.md
      - Plan whole-body motions: howto/planning.md
      - "Planning: where the robot stands": howto/spots.md
      - "Planning: holding one object while the other hand works": howto/planning-holding.md
      - "Planning: carrying an object to another spot": howto/carrying.md
      - "Planning: how the hands get from one key posture to the next": howto/planning-hand-paths.md
      - Simulate a plan: howto/simulate.md
      - Simulate a real robot: howto/simulate-real-robots.md
      - Walking and balance in simulation: howto/simulate-balance.md
      - "Planning with physics: hands, contacts, obstacles": howto/planning-physics.md
      - "Planning with physics: retiming, ZMP, joined steps": howto/planning-dynamics.md
      - "Planning: the motion between the rows, as played": howto/planning-played.md
      - "Planning speed: where the time goes": howto/planning-speed.md
      - "Robots: add a humanoid": howto/add-humanoid.md
      - "Robots: hands and the grasp frame": howto/hands.md
      - Scale out on Dask: howto/dask.md
      - The 3D viewer: howto/viewer.md
      - "Security: the viewer and Dask": howto/security.md
      - "Hostile input: bags, BOP datasets, calibrations": howto/input-safety.md
      - "Numbers, seeds and outputs": howto/numbers-seeds-and-outputs.md
      - A realistic benchmark of your own (Blender Cycles): howto/realistic-benchmark.md
      - Library use: howto/library.md
  - Reference:
      - Command line: reference/cli.md
      - Knowledge format: reference/knowledge-format.md
      - File formats: reference/formats.md
      - Diagnostics of validate: reference/validate.md
      - Safety of inputs: reference/input-safety.md
      - API:
          - kbtool (public API): api/kbtool.md
          - tasks: api/tasks.md
          - knowledge: api/knowledge.md
          - sensors: api/sensors.md
          - scene: api/scene.md
          - vision: api/vision.md
          - planning: api/planning.md
          - simulation: api/simulation.md
          - render: api/render.md
          - evaluation: api/evaluation.md
          - reports: api/reports.md
          - viewer: api/viewer.md
          - geometry: api/geometry.md
          - io and errors: api/io.md
  - Explanation:
      - The paper's method: explanation/method.md
      - kbtool's additions: explanation/additions.md
      - Every trajectory sample a posture: explanation/trajectory.md
      - Where kbtool is not reliable: explanation/reliability.md
      - Unknown clutter: explanation/unknown-clutter.md
      - Self-localisation in partly modelled scenes: explanation/self-localization.md
      - 6-DoF recognition and sequences: explanation/six-dof-and-sequences.md
      - How the code is organised: explanation/architecture.md
  - Benchmarks: benchmarks.md
  - Development: development.md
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
