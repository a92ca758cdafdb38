# Table of contents. Executed notebooks are written by `make notebooks` into book/generated/ (git-ignored);
# list them here as book/generated/<run name> (see runs.yml).
format: jb-book
root: book/intro
parts:
  - caption: The paper, section by section
    chapters:
      - file: book/generated/equations_of_motion
      - file: book/generated/multiple_scales
      - file: book/generated/fig2_moon_wickert
      - file: book/generated/fig3_full_vs_quasistatic
      - file: book/generated/fig4_viscoelastic_Ee400
        title: "Figure 4: damping, E_e = 400"
      - file: book/generated/fig5_viscoelastic_Ee800
        title: "Figure 5: damping, E_e = 800"
      - file: book/generated/fig6_viscoelastic_Ee1000
        title: "Figure 6: damping, E_e = 1000"
  - caption: Beyond the paper
    chapters:
      - file: book/generated/first_order_correction
        title: "Eqs. (66)-(72): the first-order correction and the response shape"
      - file: book/generated/validation_dns
        title: "Direct numerical simulation against multiple scales"
      - file: book/generated/harmonic_balance
        title: "Harmonic balance: the whole curve from the PDE"
  - caption: Verdicts
    chapters:
      - file: book/report
      - file: book/errata
  - caption: Using this repository
    chapters:
      - file: book/reproduce
      - file: book/references
