site_name: amsv-blocks
site_description: python-control blocks for autonomous marine surface vessels - spiral path planning, obstacle avoidance, finite-time path following
docs_dir: docs
site_dir: build/site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/package_tree.py
  - docs/hooks/api_pages.py
  - docs/hooks/figures.py
  - docs/hooks/checks.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    primary: indigo
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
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
  - mkdocs-jupyter:
      # executed at every build (outputs are not stored in git), in a fresh kernel each;
      # a cell that raises fails the build
      include: ["notebooks/*.ipynb"]
      execute: true
      allow_errors: false
      kernel_name: python3
      include_source: true
      ignore_h1_titles: false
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
            filters: public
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
  - Notebooks:
      - Quick start: notebooks/quick_start.ipynb
      - Your own ship: notebooks/own_ship.ipynb
      - Your own guidance law: notebooks/own_guidance.ipynb
      - Avoidance and replanning: notebooks/avoidance.ipynb
      - Linearise and Bode: notebooks/linearise_bode.ipynb
      - A campaign's table: notebooks/campaign_table.ipynb
  - Your own route:
      - Tutorial: tutorial.md
      - Command line: cli.md
      - Scenario files: scenario_files.md
      - Your own ship: own_ship.md
      - Your own guidance law: own_law.md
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
