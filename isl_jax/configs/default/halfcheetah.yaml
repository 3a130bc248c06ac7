# Halfcheetah's entry of the default preset, "ISL + ARS update": all agents but two in antithetic
# pairs about a centre moved by their estimate. Its history: docs/locomotion.md, "The entries".

hidden: []                       # hidden layer widths of the MLP policy
imitate_low: -0.052              # imitation range a of U(a, b) (Eq. 11)
imitate_high: 0.052              # imitation range b of U(a, b) (Eq. 11)
test_episodes: 1                 # test episodes of each generation's best agent
alpha_max: 2.0                   # largest Levy step size (Eq. 10)
paired_shift: false              # with paired_tests: a re-test moves every archive entry's score with the best's
archive_size: 10                 # agents kept in the archive R (top-k by test return)
final_select: 20                 # a selection at the budget's end: every archived agent plays this many episodes
train_horizon: 250               # training and test episodes end after this many steps (0: the episode limit)
param: "plain"                   # theta -> weights: plain (w = theta, the paper) or fan_in (w = gain * theta / sqrt(fan_in))
output_gain: 1.0                 # fan_in: gain of the output heads
init_scale: 0.01                 # std of the initial N(0, s^2) sampling of theta
pop: 66                          # population size P
split: [1, 64, 1]                # learn,imitate,self-study: counts summing to --pop, or fractions summing to 1
centre_step: 0.6666666666666667  # the styles follow a centre that moves, after every generation, by this x the direction its ...
pair_top: 4                      # with centre_step: only the N pairs with the highest max(f+, f-) enter the estimate
imitate_noise: "absolute"        # imitation change: relative
p_full: 1.0                      # imitation: probability of perturbing every parameter
clip: 100.0                      # clamp factor on best's per-layer bounds
