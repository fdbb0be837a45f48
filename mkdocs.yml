# The user guide: `mkdocs build --strict --site-dir build/site` (Debian's mkdocs),
# or `cmake --build build --target docs`; `mkdocs serve` to browse it while editing.
# The test Docs.SiteBuildsWithoutBrokenLinks builds it in CI.
site_name: Kinematic calibration engine — user guide
docs_dir: docs
site_dir: build/site
theme:
  name: readthedocs
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
nav:
  - Home: index.md
  - Install, build, test: install.md
  - Workflows:
      - Laser tracker (your own robot): tracker.md
      - Cameras and hand–eye: cameras.md
      - Self-touch on skin: self-touch.md
      - Planes and closed loops: planes-closed-loop.md
      - Several kinds at once: fusion.md
      - Analysis and planning: analysis.md
      - Speed and bench: bench.md
  - Reference:
      - Everything it does: features.md
      - File formats: formats.md
      - Data safety and hardening: safety.md
      - Correctness checks: correctness.md
      - The papers reproduced: reproductions.md
      - Architecture: architecture.md
      - Adding a measurement kind: adding_a_kind.md
      - Glossary: glossary.md
      - Published facts the code cites: reference.md
