# The leaderboard's settings: a submission is trained (or its predictions scored) on each of these
# training variants, and compared with the paper's rows of the named table (its six methods) and
# with the in-tree methods run under the same profile.
settings:
  - {variant: asym-50, reference_table: II}
  - {variant: asym-70, reference_table: II}
  - {variant: asym-90, reference_table: II}
  - {variant: trail-mild, reference_table: III}
  - {variant: trail-moderate, reference_table: III}
  - {variant: trail-severe, reference_table: III}
