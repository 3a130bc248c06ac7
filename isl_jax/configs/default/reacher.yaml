# Reacher's entry of the default preset: three training episodes per agent (docs/ablation.md).

episodes: 3  # training episodes per agent
