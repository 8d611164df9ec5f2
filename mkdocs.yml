site_name: wheeliekit
site_description: Trajectory optimisation and robustness analysis of wheelchairs on two wheels
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false   # the built site opens from the file system, offline
theme:
  name: material
  font: false               # no fonts fetched from the network
  features:
    - navigation.sections
    - navigation.top
    - toc.integrate         # a page's contents in the left column: the text also gets the right one's width
    - content.code.copy
plugins:
  - search                  # Material's search, which also works from the file system:
  - offline                 # its index inlined as a script (search/search_index.js), its worker run
                            # in an iframe by the shim vendored in docs/assets (extra.polyfills: the
                            # plugin would otherwise load it from unpkg.com)
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            show_root_heading: true
            members_order: source
            docstring_style: google
            show_if_no_docstring: true
hooks:
  - docs/_hooks/generate.py
extra:
  polyfills:
    - assets/vendor/iframe-worker/shim.js
extra_css:
  - assets/wheeliekit.css   # code blocks wrap; the reference's tables never break a name
markdown_extensions:
  - admonition
  - tables
  - md_in_html              # the reference's tables inside a <div class="wk-fields">
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
exclude_docs: |
  _hooks/
nav:
  - Home: index.md
  - Tutorials:
      - A first lift-off: tutorials/first-liftoff.md
      - A first sweep: tutorials/first-sweep.md
      - A first fitting table: tutorials/first-fitting-table.md
      - A first balance design: tutorials/first-balance-design.md
      - The Python API in one page: tutorials/python.md
  - How-to guides:
      - Your own user and chair: how-to/own-user-and-chair.md
      - Measuring your chair: how-to/measuring-your-chair.md
      - Parameters from a recorded trial: how-to/identify-from-a-trial.md
      - Robust gains for a box of users: how-to/robust-gains.md
      - The trunk-assisted lift-off: how-to/trunk-liftoff.md
      - Curbs: how-to/curbs.md
      - Slopes and ramps: how-to/slopes-and-ramps.md
      - Static stability: how-to/static-stability.md
      - Dynamic stability of a setup: how-to/dynamic-stability.md
      - Sweeps and a Dask cluster: how-to/sweeps.md
      - Certificates: how-to/certificates.md
      - C export and the firmware in the loop: how-to/firmware.md
      - Reports and the fitting table: how-to/reports.md
  - Explanations:
      - The models: explanations/models.md
      - "Seed 000: the wheelie": explanations/seed000.md
      - Parameter readings: explanations/readings.md
      - The closed loop: explanations/closed-loop.md
      - Uncertainty: explanations/uncertainty.md
      - "Seed 001: the self-balancing chair": explanations/seed001.md
      - Seed 001's tables: explanations/seed001-tables.md
      - Architecture: explanations/architecture.md
      - Benchmarks: explanations/benchmarks.md
      - Known limitations: explanations/limitations.md
  - Examples gallery: gallery.md
  - Reproduction: reproduction.md
  - Reference:
      - Commands at a glance: reference/commands-overview.md
      - Every command and option: reference/cli.md
      - Study-spec schema: reference/study-spec.md
      - Option and parameter models: reference/options.md
      - Column dictionaries: reference/columns.md
      - Python API: reference/api.md
