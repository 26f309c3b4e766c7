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
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false

sphinx:
  config:
    html_static_path: ["_widgets"]
    mathjax_path: "mathjax/tex-chtml.js"
    nb_ipywidgets_js:
      require.min.js: {}
      embed-amd.js:
        data-jupyter-widgets-cdn: "_static/"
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
