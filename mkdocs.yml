# The documentation site: `mkdocs build --strict` (CI builds it into a temporary folder; `mkdocs serve` to browse).
# The pages are the Markdown files under docs/, which pytest also runs as doctests (--doctest-glob=*.md).
site_name: kinmix
site_description: Shear viscosity of moderately dense granular binary mixtures — kinetic theories and Enskog simulation
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true

# The math is rendered by KaTeX, vendored under docs/assets/katex (npm package katex, MIT licence), so the site works offline.
extra_javascript:
  - assets/katex/katex.min.js
  - assets/katex/contrib/auto-render.min.js
  - assets/javascripts/katex-init.js
extra_css:
  - assets/katex/katex.min.css
  - assets/stylesheets/math.css

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [".", "plugins"]
          options:
            docstring_style: numpy
            docstring_options:
              # attrs classes document their fields as parameters of the generated __init__, which griffe cannot see
              warn_unknown_params: false
            members_order: source
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
            heading_level: 2

nav:
  - Home: index.md
  - Using kinmix:
      - Command line: cli.md
      - Scenes: scenes.md
      - Running on a cluster: cluster.md
      - Plugins: plugins.md
  - Physics and methods:
      - Kinetic theories: theory.md
      - Polydisperse mixtures: polydisperse.md
      - Reduced units: units.md
      - The ESMC simulation: simulation.md
      - The ESMC kernel, step by step: kernel.md
      - Convergence: convergence.md
      - Stability of the theories: stability.md
      - Errata: errata.md
  - The paper's figures:
      - Fig. 1: figures/fig1.md
      - Fig. 2: figures/fig2.md
      - Fig. 3: figures/fig3.md
      - Fig. 4: figures/fig4.md
      - Fig. 5: figures/fig5.md
      - "Thermostats: eta*(alpha), Gaussian and bath": figures/bath.md
  - Architecture: architecture.md
  - API reference:
      - kinmix: api/index.md
      - kinmix.plugin: api/plugin.md
      - kinmix.theory.mixture: api/mixture.md
      - kinmix.theory.evaluation and kinmix.theory.cooling: api/theory.md
      - kinmix.theory.units and kinmix.theory.pressure: api/units.md
      - kinmix.esmc: api/esmc.md
      - kinmix.theory.interfaces: api/interfaces.md
      - kinmix.registry: api/registry.md
      - kinmix.scenes.quantity and kinmix.scenes.rows: api/quantity.md
      - kinmix.errors: api/errors.md
      - kinmix.limits: api/limits.md
      - kinmix.parameters: api/parameters.md
