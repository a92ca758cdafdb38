# Table of contents. Executed notebooks are written by `make notebooks` into book/generated/ (git-ignored);
# list them here as book/generated/<run name> (see runs.yml).
# A `title:` here is the page's title everywhere (heading, browser tab, sidebar, previous/next; see
# book/_ext/beltvib_toc_titles.py): give one where the notebook's heading does not name the page alone
# (three runs of one template) or holds math. Plain text only: Unicode subscripts, no TeX.
format: jb-book
root: book/intro
parts:
  - caption: "Verdicts: the paper judged by the PDE"
    chapters:
      - file: book/generated/paper_by_the_pde
        title: "The paper judged by the PDE: every figure and claim in three columns"
  - caption: The paper, section by section
    chapters:
      - file: book/generated/equations_of_motion
      - file: book/generated/multiple_scales
      - file: book/generated/fig2_moon_wickert
      - file: book/generated/fig3_full_vs_quasistatic
      - file: book/generated/fig4_viscoelastic_Ee400
        title: "Figure 4: viscoelastic damping at Eₑ = 400, the maximum-amplitude reductions"
      - file: book/generated/fig5_viscoelastic_Ee800
        title: "Figure 5: viscoelastic damping at Eₑ = 800"
      - file: book/generated/fig6_viscoelastic_Ee1000
        title: "Figure 6: viscoelastic damping at Eₑ = 1000"
  - caption: Beyond the paper
    chapters:
      - file: book/generated/first_order_correction
        title: "Eqs. (66)-(72): the first-order correction v₁ and the spatial shape of the response"
      - file: book/generated/validation_dns
        title: "Direct numerical simulation against multiple scales, under both forcings"
      - file: book/generated/harmonic_balance
        title: "Harmonic balance: the whole response curve, under both forcings"
      - file: book/generated/multimode
        title: "The consistent first order: multiple scales over the resonant modes k, 3k, 5k, …"
      - file: book/generated/reach
        title: "The reach of the consistent theory: how small must the forcing be?"
      - file: book/generated/material_law
        title: "The Kelvin law with the material derivative, side by side with the paper's"
      - file: book/generated/validity_maps
        title: "Validity maps on a small grid: where multiple scales meets the accuracy goal"
  - caption: Verdicts
    chapters:
      - file: book/report
      - file: book/errata
  - caption: Using this repository
    chapters:
      - file: book/reproduce
      - file: book/methods
      - file: book/references
