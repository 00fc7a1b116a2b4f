site_name: ffgen
site_description: >-
  Feedforward actuator controllers for real-time hybrid simulation: BDM/CDM derivation,
  fitting, code generation and evaluation
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: public
            show_if_no_docstring: false
            heading_level: 2

nav:
  - Home: index.md
  - Guides:
      - Code generation: codegen.md
      - "Bad data: what the emitted code does": safety.md
      - S-function and MEX: sfunction-mex.md
      - "Lab code: realizations, banks, builds": lab-code.md
      - "Lab code: LQG, FMU": lab-lqg-fmu.md
      - "Adaptive feedforward code": adaptive-code.md
      - Adding a target: adding-a-target.md
      - Fitting: fit.md
      - "Derivative sources and --auto": auto.md
      - Coupled actuators (MIMO): mimo.md
      - Evaluation: evaluation.md
      - LQG and reports: lqg-report.md
      - RTHS benchmark: rths.md
      - RTHS controllers: rths-controllers.md
      - Adaptive feedforward in the loops: adaptive.md
      - Identification: identify.md
      - Design notes: design-notes.md
  - API reference:
      - Overview: api/index.md
      - derive: api/derive.md
      - fit: api/fit.md
      - identify: api/identify.md
      - analysis: api/analysis.md
      - rths: api/rths.md
      - backends: api/backends.md
      - designers: api/designers.md
      - report: api/report.md
      - config: api/config.md
      - files: api/files.md
      - lti: api/lti.md
      - errors: api/errors.md
