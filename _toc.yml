format: jb-book
root: book/intro
parts:
  - caption: The tasks
    chapters:
      - file: notebooks/01_tmaze
  - caption: Back matter
    chapters:
      - file: book/references
