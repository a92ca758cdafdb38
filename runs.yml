# The papermill manifest: every notebook run of the book.
# name: output notebook book/generated/<name>.ipynb (figures and data in book/generated/<name>/)
# template: the papermill template under notebooks/
# parameters: injected into the cell tagged `parameters` (literals only)
# timeout: per-cell execution timeout in seconds
# cost: about how many seconds of one core the run takes (measured; a scheduling hint only, not part of the cache
#       key): a clean build on Dask starts the longest runs first; later builds use the durations they record.
#       The hints: the kernel CPU (user + sys) each run recorded in a clean build of 24 Dec 2026 (bookrun --timings),
#       after the RK4 period map and the first-order slow flow were compiled (session 12)
runs:
  - name: equations_of_motion
    template: notebooks/equations_of_motion.md
    parameters: {}
    timeout: 600
    cost: 2   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: multiple_scales
    template: notebooks/multiple_scales.md
    parameters: {}
    timeout: 600
    cost: 2   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: fig2_moon_wickert
    template: notebooks/fig2_moon_wickert.md
    parameters: {}
    timeout: 900
    cost: 10   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: fig3_full_vs_quasistatic
    template: notebooks/fig3_full_vs_quasistatic.md
    parameters: {}
    timeout: 600
    cost: 2   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: fig4_viscoelastic_Ee400
    template: notebooks/viscoelastic_damping.md
    parameters: {Ee: 400.0, figure_number: 4}
    timeout: 900
    cost: 2   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: fig5_viscoelastic_Ee800
    template: notebooks/viscoelastic_damping.md
    parameters: {Ee: 800.0, figure_number: 5, explained_on: fig4_viscoelastic_Ee400}
    timeout: 900
    cost: 2   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: fig6_viscoelastic_Ee1000
    template: notebooks/viscoelastic_damping.md
    parameters: {Ee: 1000.0, figure_number: 6, explained_on: fig4_viscoelastic_Ee400}
    timeout: 900
    cost: 2   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: first_order_correction
    template: notebooks/first_order_correction.md
    parameters: {}
    timeout: 600
    cost: 4   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: harmonic_balance
    template: notebooks/harmonic_balance.md
    parameters: {}
    timeout: 1200
    cost: 15   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: validation_dns
    template: notebooks/validation_dns.md
    parameters: {}
    timeout: 900
    cost: 21   # kernel CPU, clean build of 24 Dec 2026 (session 13: compiled AFT and order-2 flow; bookrun --timings)
  - name: multimode
    template: notebooks/multimode.md
    parameters: {backbone_Ee: [400.0, 800.0, 1000.0]}
    timeout: 1800
    cost: 70   # kernel CPU (session 15: the M rule on every case; bookrun --timings)
  - name: reach
    template: notebooks/reach.md
    parameters: {}
    timeout: 900
    cost: 280   # kernel CPU (session 15, a loaded machine: verdicts decided by one more level; bookrun --timings)
  - name: material_law
    template: notebooks/material_law.md
    parameters: {}
    timeout: 900
    cost: 29   # kernel CPU (session 15: HB and M by the rule; bookrun --timings)
  - name: validity_maps
    template: notebooks/validity_maps.md
    parameters: {}
    timeout: 1800
    cost: 37   # kernel CPU (session 15: the reference refined by the rule, up to two levels more; bookrun --timings)
  - name: paper_by_the_pde
    template: notebooks/paper_by_the_pde.md
    parameters: {}
    timeout: 1200
    cost: 125   # kernel CPU (session 19: the damped tips converged by the package's rule; bookrun --timings)
