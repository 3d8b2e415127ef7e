site_name: trajgen
site_description: Language models as zero-shot trajectory generators, runnable and measurable.
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  font: false   # the system's fonts: the site loads nothing from elsewhere
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - search.highlight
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
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guides:
      - Running an episode: guides/episodes.md
      - Models and endpoints: guides/models.md
      - Any instruction on any scene: guides/instructions.md
      - Commands in a row: guides/chat.md
      - From an MCP client: guides/mcp.md
      - From Python: guides/python.md
      - A Gymnasium environment: guides/gymnasium.md
      - Experiments and reports: guides/experiments.md
      - Training data (LeRobot): guides/export.md
      - Results packs: guides/packs.md
      - Seeing an episode: guides/seeing.md
      - Stills and Rerun recordings: guides/stills.md
      - What the model sees: guides/prompt.md
      - Robots: guides/robots.md
      - Perception on a real set-up: guides/perception.md
      - Adding a task: guides/tasks.md
  - Reference:
      - Command line: cli.md
      - Architecture: architecture.md
      - Security model: security.md
      - Benchmarks: benchmarks.md
      - Differences from the paper: differences.md
      - Glossary: glossary.md
