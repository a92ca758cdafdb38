# The papermill manifest: every notebook run of the book.
# name: output notebook book/generated/<name>.ipynb (figures and data in book/generated/<name>/)
# template: the papermill template under notebooks/
# parameters: injected into the cell tagged `parameters` (literals only)
# timeout: per-cell execution timeout in seconds
runs: []
