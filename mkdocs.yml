site_name: kernel_drake
site_description: Null-space ("kernel") trajectories that hold a redundant arm's tool pose while it is pushed, as a Drake systems diagram
docs_dir: docs
# every link and anchor checked (a warning fails the strict build)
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
  - Manuals:
      - The method: method.md
      - Scenario files: scenarios.md
      - The kernel-drake command: commands.md
      - Recordings: recordings.md
      - Push the arm yourself (live): live.md
      - The force-aware law in use: force_aware.md
      - Studies on Dask: studies.md
      - The force envelope: envelope.md
      - Drilling: drilling.md
      - Contact tasks: contact.md
      - Realistic hardware: hardware.md
      - Performance: performance.md
      - Architecture: architecture.md
  - API:
      - Ground (config, data, outputs): api/ground.md
      - kinematics: api/kinematics.md
      - robot: api/robot.md
      - systems: api/systems.md
      - systems.hardware: api/systems_hardware.md
      - sim: api/sim.md
      - viz: api/viz.md
      - studies: api/studies.md
      - experiments: api/experiments.md
      - apps: api/apps.md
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
            members_order: source
            show_if_no_docstring: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
