site_name: uavplan
site_description: Command-line UAV mission planner; fused RRT* paths to QGroundControl plans and MAVLink missions
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: info
    unrecognized_links: warn
nav:
  - Home: index.md
  - Worlds and world kinds: worlds.md
  - Buildings as prisms: prisms.md
  - Maps and GeoJSON: maps.md
  - Terrain and altitude frames: terrain.md
  - Planners and presets: planners.md
  - baifr and the paper: baifr.md
  - From path to mission: mission.md
  - Limits kept and the run's verdict: limits.md
  - Corners the autopilot cuts: corners.md
  - Figures: plotting.md
  - Files: files.md
  - Flying it: flying.md
  - Uploads that recover: uploads.md
  - Benchmarks: benchmarks.md
  - Python API: api.md
  - Engine notes: engine.md
  - The compiled growth step: compiled-growth.md
  - Exit codes: exit-codes.md
  - Writing these docs: contributing.md
