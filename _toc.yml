# Table of contents. Executed notebooks are written by `make notebooks` into book/generated/ (git-ignored);
# list them here as book/generated/<run name> (see runs.yml).
format: jb-book
root: book/intro
parts:
  - caption: The paper, section by section
    chapters:
      - file: book/generated/fig3_full_vs_quasistatic
