# The papermill manifest: every notebook run of the book.
# name: output notebook book/generated/<name>.ipynb (figures and data in book/generated/<name>/)
# template: the papermill template under notebooks/
# parameters: injected into the cell tagged `parameters` (literals only)
# timeout: per-cell execution timeout in seconds
# cost: about how many seconds of one core the run takes (measured; a scheduling hint only, not part of the cache
#       key): a clean build on Dask starts the longest runs first; later builds use the durations they record.
#       The hints other than multimode* and validity_maps: the kernel CPU (user + sys) each run recorded in a clean
#       build of 16 Dec 2026 (bookrun --timings)
runs:
  - name: equations_of_motion
    template: notebooks/equations_of_motion.md
    parameters: {}
    timeout: 600
    cost: 3
  - name: multiple_scales
    template: notebooks/multiple_scales.md
    parameters: {}
    timeout: 600
    cost: 2
  - name: fig2_moon_wickert
    template: notebooks/fig2_moon_wickert.md
    parameters: {}
    timeout: 900
    cost: 26   # both forcings; the kernel's malloc thresholds (measured 23 Dec 2026, bookrun --timings: 44 s before)
  - name: fig3_full_vs_quasistatic
    template: notebooks/fig3_full_vs_quasistatic.md
    parameters: {}
    timeout: 600
    cost: 4   # both forcings (measured 23 Dec 2026, bookrun --timings)
  - name: fig4_viscoelastic_Ee400
    template: notebooks/viscoelastic_damping.md
    parameters: {Ee: 400.0, figure_number: 4}
    timeout: 900
    cost: 2
  - name: fig5_viscoelastic_Ee800
    template: notebooks/viscoelastic_damping.md
    parameters: {Ee: 800.0, figure_number: 5}
    timeout: 900
    cost: 2
  - name: fig6_viscoelastic_Ee1000
    template: notebooks/viscoelastic_damping.md
    parameters: {Ee: 1000.0, figure_number: 6}
    timeout: 900
    cost: 2
  - name: first_order_correction
    template: notebooks/first_order_correction.md
    parameters: {}
    timeout: 600
    cost: 7
  - name: harmonic_balance
    template: notebooks/harmonic_balance.md
    parameters: {}
    timeout: 900
    cost: 48
  - name: harmonic_balance_printed
    template: notebooks/harmonic_balance.md
    parameters: {forcing_convention: printed, dns_resonance_span: [0.225, 0.26], convergence_span: [0.235, 0.265]}
    timeout: 900
    cost: 121   # measured 23 Dec 2026 (bookrun --timings; 131 s before the Floquet multipliers where stability changes)
  - name: validation_dns
    template: notebooks/validation_dns.md
    parameters: {}
    timeout: 600
    cost: 66
  - name: validation_dns_printed
    template: notebooks/validation_dns.md
    parameters: {forcing_convention: printed, fold_span: [0.23, 0.29], qs_span: [0.22, 0.3], zoom_span: [0.21, 0.24],
                 total_slope_span: [0.23, 0.27]}
    timeout: 600
    cost: 66
  - name: multimode
    template: notebooks/multimode.md
    parameters: {backbone_Ee: [400.0, 800.0, 1000.0]}
    timeout: 1800
    cost: 365   # measured 23 Dec 2026 (bookrun --timings; 472 s before the local HB levels)
  - name: reach
    template: notebooks/reach.md
    parameters: {}
    timeout: 900
    cost: 51   # kernel CPU measured 23 Dec 2026 (bookrun --timings); the cap of issue 21 item 5 is 60 s
  - name: material_law
    template: notebooks/material_law.md
    parameters: {}
    timeout: 900
    cost: 14
  - name: validity_maps
    template: notebooks/validity_maps.md
    parameters: {}
    timeout: 1800
    cost: 78
  - name: paper_by_the_pde
    template: notebooks/paper_by_the_pde.md
    parameters: {}
    timeout: 1200
    cost: 82
