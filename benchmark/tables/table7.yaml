# Table VII of the paper: DPR-Occ's components at 70 % noise. "Standard" is the base method (the
# same run as Table I's 70 % row); then PLL (disambiguation), + NL (suppression), + SNTD
# (regularisation).
table: VII
title: Ablation of the robust learning components at 70 % noise
layout: summary
columns: [Standard, Disamb., Supp., Regu.]
rows:
  - {id: standard, cells: ["yes", "", "", ""], variant: asym-70, method: base}
  - {id: pll, cells: ["yes", "yes", "", ""], variant: asym-70, method: dpr-occ, overrides: {components: [pll]}}
  - {id: pll-nl, cells: ["yes", "yes", "yes", ""], variant: asym-70, method: dpr-occ, overrides: {components: [pll, nl]}}
  - {id: pll-nl-sntd, cells: ["yes", "yes", "yes", "yes"], variant: asym-70, method: dpr-occ, overrides: {components: [pll, nl, sntd]}}
