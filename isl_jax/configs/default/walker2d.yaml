# Walker2d's entry of the default preset, "ISL + ARS update". Its history: docs/locomotion.md,
# "The entries".

reward_shift: 0.95         # training fitness: subtract this from every step's reward of training and test episodes
hidden: []                 # hidden layer widths of the MLP policy
imitate_low: -0.0433       # imitation range a of U(a, b) (Eq. 11)
imitate_high: 0.0433       # imitation range b of U(a, b) (Eq. 11)
test_episodes: 1           # test episodes of each generation's best agent
alpha_max: 1.0             # largest Levy step size (Eq. 10)
paired_shift: false        # with paired_tests: a re-test moves every archive entry's score with the best's
param: "plain"             # theta -> weights: plain (w = theta, the paper) or fan_in (w = gain * theta / sqrt(fan_in))
output_gain: 1.0           # fan_in: gain of the output heads
init_scale: 0.01           # std of the initial N(0, s^2) sampling of theta
pop: 82                    # population size P
split: [1, 80, 1]          # learn,imitate,self-study: counts summing to --pop, or fractions summing to 1
centre_step: 1.2           # the styles follow a centre that moves, after every generation, by this x the direction its ...
pair_top: 30               # with centre_step: only the N pairs with the highest max(f+, f-) enter the estimate
imitate_noise: "absolute"  # imitation change: relative
p_full: 1.0                # imitation: probability of perturbing every parameter
clip: 100.0                # clamp factor on best's per-layer bounds
