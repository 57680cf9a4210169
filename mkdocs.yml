# The docs site: `pip install -e ".[docs]" && mkdocs serve` (or `mkdocs build --strict`, as .ci/run does).
site_name: ciberrato-gym
site_description: The CiberRato maze-robot simulator as Gymnasium environments, bit-exact with the official one
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks.py
  griffe_rest.py
  make_images.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
hooks:
  - docs/hooks.py
extra:
  source_url: ""  # the repository's web address: links to files outside docs/ point there
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_rest.py:RestRoles
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tasks:
      - Overview: tasks/index.md
      - The bare simulator: tasks/bare.md
      - C1 control: tasks/c1.md
      - C2 mapping: tasks/c2.md
      - C3 planning: tasks/c3.md
      - C4 localisation, mapping, planning: tasks/c4.md
      - The line years (2022/23, 2023/24): tasks/line.md
  - Sensors: sensors.md
  - Vector envs: vector.md
  - Command line: cli.md
  - Run your agent:
      - The UDP server: server.md
      - The browser viewer: web.md
  - Grade and score:
      - Grading an agent: grade.md
      - Scoring: scoring.md
  - Baselines:
      - The classical C4 agent: classical.md
      - The line follower: line.md
      - Tuning: tuning.md
      - A learned C1 policy (PPO): ppo.md
      - Notebooks: notebooks.md
  - Fidelity: fidelity.md
  - Performance: performance.md
  - Limits: limits.md
  - Design: design.md
  - Architecture: architecture.md
  - Specification: spec.md
  - API reference:
      - ciberrato_gym: api/index.md
      - Environments: api/envs.md
      - Policies and rollout: api/policies.md
      - Scoring: api/scoring.md
      - File formats: api/formats.md
      - Physics: api/physics.md
      - Mazes, resources: api/mazes.md
      - Traces, replay, logs: api/replay.md
      - Server: api/server.md
      - Viewer: api/web.md
      - Command line helpers: api/cli.md
