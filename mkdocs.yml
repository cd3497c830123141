site_name: RevolveRL
site_description: End-goal-driven reward discovery by genetic programming, with PPO on TorchRL.
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

extra_css:
  - stylesheets/extra.css

hooks:
  - docs/hooks/config_reference.py

# the hooks are build code, not pages
exclude_docs: |
  hooks/

# the committed runs' own files (tables, summaries, example outputs) are pages, reached from the
# results book's links, not from the navigation
not_in_nav: |
  results/**
  examples/**

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: ["."]   # the repository root (the hook makes it absolute): bench/README.md comes in from where it lives
      check_paths: true  # a moved or missing snippet fails the build

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: google
            docstring_options:
              ignore_init_summary: true
              # the package's docstrings document several parameters in one entry (`task, reward: ...`)
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false
            heading_level: 1   # each API page is one package: its heading is the page title

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Guides:
      - Train with one reward: guides/train.md
      - Evolve a reward: guides/evolve.md
      - Compare and report: guides/compare.md
      - Your own environment: guides/own-env.md
      - Sweeps with Hydra multirun: guides/sweeps.md
      - Ray and SLURM: guides/cluster.md
      - Tracking with wandb: guides/wandb.md
      - GPU: guides/gpu.md
      - Evolved rewards in SB3, CleanRL, gymnasium: guides/other-libraries.md
      - Troubleshooting: troubleshooting.md
  - Reference:
      - Configuration: reference/config.md
      - Tasks: reference/tasks.md
      - API:
          - revolverl: reference/api/revolverl.md
          - revolverl.api: reference/api/api.md
          - revolverl.gp: reference/api/gp.md
          - revolverl.tasks: reference/api/tasks.md
          - revolverl.envs: reference/api/envs.md
          - revolverl.rl: reference/api/rl.md
          - revolverl.evaluation: reference/api/evaluation.md
          - revolverl.baselines: reference/api/baselines.md
          - revolverl.analysis: reference/api/analysis.md
          - revolverl.runtime: reference/api/runtime.md
  - Results:
      - The results book: results.md
      - Baselines: baselines.md
      - Benchmarks: benchmarks.md
      - MuJoCo Warp: mujoco_warp.md
