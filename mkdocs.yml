site_name: amsv-blocks
site_description: python-control blocks for autonomous marine surface vessels - spiral path planning, obstacle avoidance, finite-time path following
docs_dir: docs
site_dir: build/site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/package_tree.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    primary: indigo
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true
  - pymdownx.highlight
  - pymdownx.arithmatex:
      generic: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["build/docs_pkgs"]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            merge_init_into_class: true
            separate_signature: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Your own route:
      - Tutorial: tutorial.md
      - Command line: cli.md
      - Scenario files: scenario_files.md
      - Your own ship: own_ship.md
  - The reproduction:
      - Equations: equations.md
      - Waves: waves.md
      - Planning: planning.md
      - Blocks: blocks.md
      - Path following: path_following.md
      - Avoidance: avoidance.md
      - Analysis: analysis.md
      - Simulation: simulation.md
      - Monte Carlo: monte_carlo.md
      - Low sideslip: low_sideslip.md
      - Navigation: navigation.md
      - Faults and GNSS: faults.md
      - Wave filter: wave_filter.md
      - Steady turn: steady_turn.md
      - Actuators: actuators.md
      - Actuator wear: wear.md
      - Step check: step_check.md
      - Fair comparison: fair_comparison.md
      - Layout: layout.md
  - API reference:
      - Overview: api/index.md
      - Blocks: api/blocks.md
      - Planning: api/planning.md
      - Avoidance: api/avoidance.md
      - Simulation and metrics: api/simulation.md
      - Systems: api/systems.md
      - Analysis: api/analysis.md
      - Scenario files and results: api/files.md
      - Pictures: api/pictures.md
      - Command line: api/cli.md
