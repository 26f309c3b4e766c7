# Jupyter Book 1.x configuration (jupyter-book build .)
title: "memrl-book: when do Transformers shine in RL?"
author: The memrl-book authors
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns:
  - ".*"
  - "**/.*"
  - ".venv"
  - "**/.venv"
  - "_build"
  - "**/__pycache__"
  - "notebooks/*.ipynb"
  - "README.md"
  - "results"
  - "runs"

execute:
  execute_notebooks: force
  timeout: 900
  allow_errors: false
  stderr_output: remove

bibtex_bibfiles:
  - references.bib

html:
  favicon: _static/favicon.svg
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false

sphinx:
  config:
    # Jupyter Book's default extensions without sphinx_thebe: the book runs no live code, and
    # under Sphinx 7.4 sphinx_thebe writes its inline configuration twice on every page (a
    # "THEBE_JS_URL has already been declared" error in the browser).
    extensions:
      - sphinx_togglebutton
      - sphinx_copybutton
      - myst_nb
      - jupyter_book
      - sphinx_comments
      - sphinx_external_toc
      - sphinx.ext.intersphinx
      - sphinx_design
      - sphinx_book_theme
      - sphinxcontrib.bibtex
    # The theme's light/dark mode: without a default, every first visit logs "invalid theme mode".
    html_context:
      default_mode: light
    # Jupyter Book serves _static/ and adds every .js and .css file in it to every page
    # (static_widgets.js and .css). _static/widgets links to _widgets/, where make puts the
    # ipywidgets and MathJax files: a linked folder is served but not scanned, so those load only
    # where the settings below ask for them.
    mathjax_path: "widgets/mathjax/tex-chtml.js"
    nb_ipywidgets_js:
      widgets/require.min.js: {}
      widgets/embed-amd.js:
        data-jupyter-widgets-cdn: "_static/widgets/"
    # Before RequireJS loads (priority 500), its configuration: the widget modules live in
    # _static/widgets/. They find their font files beside their module address, which RequireJS
    # would otherwise put under the page's own folder (where no fonts are).
    html_js_files:
      - - null
        - priority: 400
          body: >-
            window.require = ((folder) => ({paths: {"@jupyter-widgets": folder,
            "@jupyter-widgets/html-manager/dist": folder}}))(new URL(
            document.documentElement.dataset.content_root + "_static/widgets", location.href).href);
    # One box per printed stream of a cell: the kernel sends a long print in several messages.
    nb_merge_streams: true
    nb_mime_priority_overrides:
      - ["html", "application/vnd.jupyter.widget-view+json", 1]
      - ["html", "application/javascript", 2]
      - ["html", "text/html", 3]
      - ["html", "image/svg+xml", 4]
      - ["html", "image/png", 5]
      - ["html", "text/markdown", 6]
      - ["html", "text/latex", 7]
      - ["html", "text/plain", 8]
    suppress_warnings: ["mystnb.unknown_mime_type"]
