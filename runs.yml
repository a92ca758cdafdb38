# The papermill manifest: every notebook run of the book.
# name: output notebook book/generated/<name>.ipynb (figures and data in book/generated/<name>/)
# template: the papermill template under notebooks/
# parameters: injected into the cell tagged `parameters` (literals only)
# timeout: per-cell execution timeout in seconds
runs:
  - name: fig3_full_vs_quasistatic
    template: notebooks/fig3_full_vs_quasistatic.ipynb
    parameters: {}
    timeout: 600
