# Hopper's entry of the default preset: a linear policy, imitation within +-0.3, one test episode, the
# alive bonus shifted off to 0.05 a step. Its history on tuning seeds: docs/locomotion.md, "The entries".

reward_shift: 0.95   # training fitness: subtract this from every step's reward of training and test episodes
hidden: []           # hidden layer widths of the MLP policy
imitate_low: -0.3    # imitation range a of U(a, b) (Eq. 11)
imitate_high: 0.3    # imitation range b of U(a, b) (Eq. 11)
test_episodes: 1     # test episodes of each generation's best agent
alpha_max: 1.0       # largest Levy step size (Eq. 10)
paired_shift: false  # with paired_tests: a re-test moves every archive entry's score with the best's
