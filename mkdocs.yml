# The documentation site: `make docs` builds it into site/ with `mkdocs build --strict`
# (a warning or a broken link is an error).  Why MkDocs + Material + mkdocstrings:
# docs/explanation/about-docs.md.  Reference pages are generated from the code at build
# time by docs/_gen/hooks.py; the examples in the pages run under `make test`
# (tests/conftest.py, Sybil).  A new feature is one page (or one section) below.
site_name: tvswarm
site_description: Symbolic verification and C code generation for distributed convex optimisation with swarm tracking
docs_dir: docs
site_dir: site
exclude_docs: |
  /_gen/
hooks:
  - docs/_gen/hooks.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  features:
    - navigation.tabs
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.suggest
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: false
nav:
  - Home: index.md
  - Tutorials:
      - tutorials/index.md
      - "The first hour: Example 1": tutorials/first-hour.md
      - "Your own cost": tutorials/own-cost.md
      - "A controller on a Cortex-M4F": tutorials/cortex-m4f.md
  - How-to guides:
      - how-to/index.md
      - Install (lock, newest, oldest): how-to/install.md
      - Tune gains at run time: how-to/tune-gains.md
      - Compare laws and pick one: how-to/compare-laws.md
      - Read a proof report: how-to/read-proof-report.md
      - Add a law block: how-to/add-law-block.md
      - Add a code-generation target: how-to/add-codegen-target.md
      - Run a sweep on a Dask cluster: how-to/dask-sweep.md
      - Single-precision controllers: how-to/single-precision.md
      - Property-test a spec: how-to/property-tests.md
      - Export to CasADi or FMI: export.md
  - Reference:
      - reference/index.md
      - Command line: reference/cli.md
      - Spec format: reference/spec.md
      - C API: reference/c-api.md
      - Python API: reference/python-api.md
      - Output files: reference/outputs.md
      - Exit codes and errors: reference/errors.md
      - Proof claims: reference/claims.md
      - Budgets: reference/budgets.md
      - Layout of the code: reference/layout.md
  - Explanation:
      - explanation/index.md
      - What is derived, two backends: explanation/derivation.md
      - Assumption checks: explanation/assumptions.md
      - How verdicts are decided: explanation/verdicts.md
      - Control laws as data: explanation/laws.md
      - Simulation: explanation/simulation.md
      - The paper's errata: explanation/errata.md
      - Design: design.md
      - About these docs: explanation/about-docs.md
  - Results:
      - results/index.md
      - Laws measured: results/laws.md
      - Benchmarks (dated): results/benchmarks.md
      - Performance notes (dated): results/performance.md
