site_name: cospeech
site_description: Co-speech gesture generation from speech, transcript and speaker identity.
site_url: https://cospeech.github.io/cospeech/
repo_url: https://github.com/cospeech/cospeech
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Training on GENEA 2022: training.md
  - Your own data: your-own-data.md
  - GENEA 2023 dyadic data: dyadic.md
  - SMPL-X motion (BEAT2): smplx.md
  - Training on BEAT2: beat2.md
  - The GENEA Leaderboard: leaderboard.md
  - Recipes: recipes.md
  - The command line: cli.md
  - Evaluation and previews: evaluation.md
  - Reliability: reliability.md
  - Extending: extending.md
  - The preset and the seed: preset.md
  - Motion data: motion.md
  - Motion representations: representations.md
  - Features: features.md
  - Data: data.md
  - Model: model.md
  - Model families: families.md
  - Your own character: character.md
  - Word timings from speech: transcribe.md
  - Live speech and game engines: avatars.md
  - Development: development.md
  - API reference: api.md
  - Changelog: changelog.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 3
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
