# The recipe preset (issue U; the screens: docs/recipe.md): one configuration for every task. A linear
# policy, 40 antithetic imitation pairs about a centre moved by their estimate (ARS's update, a step of 1 noise
# std), one learner and one self-study agent beside them (the stride learners of the first form carried no
# weight at the paper's budget: docs/recipe.md). Two settings follow from the task's facts by rules
# written once (presets.recipe_rules, envs.facts), not from this file: reward_shift is the task's alive
# bonus, and train_horizon is 250 where the body stands at zero action, else 0 (whole episodes). An entry
# (recipe/<task>.yaml) holds facts about a body only.

pop: 82                       # population size P
split: [1, 80, 1]             # learn,imitate,self-study: counts summing to --pop, or fractions summing to 1
clip: 100.0                   # clamp factor on best's per-layer bounds
p_full: 1.0                   # imitation: probability of perturbing every parameter
centre_step: 1.0              # the styles follow a centre that moves, after every generation, by this x the direction its ...
pair_top: 0                   # with centre_step: only the N pairs with the highest max(f+, f-) enter the estimate
clock: []                     # the controller's clock: periods in steps, N,M,..
test_centre: false            # with centre_step: each generation tests the centre after its move
pair_starts: false            # with centre_step and common keys: each antithetic imitation pair meets a start state of its own
step_tests: 0                 # with centre_step: the learners test N strides of 1/2 to 2 times the centre's last move ...
pair_std: "all"               # the fitness spread the pairs' estimate is divided by: all
alpha_schedule: "cos_p2"      # Eq. 10 reading: cos_p2 = cos(pi/2 p^2), cos2 = cos(pi/2 p)^2
param: "plain"                # theta -> weights: plain (w = theta, the paper) or fan_in (w = gain * theta / sqrt(fan_in))
hidden_gain: 1.0              # fan_in: gain of the hidden layers
output_gain: 1.0              # fan_in: gain of the output heads
init_scale: 0.01              # std of the initial N(0, s^2) sampling of theta
noise: "none"                 # training action noise: state (log-variance head), bounded (std in [0.01, 0.5]) or none
normalize_obs: true           # normalise observations by running statistics of the training episodes (true/false)
common_keys: true             # every agent of a generation meets the same start states and noise (true/false)
episodes: 1                   # training episodes per agent
retest: true                  # re-test the archived best every generation
paired_tests: true            # with retest: the generation's best and the archived best are tested on the same start states ...
paired_shift: false           # with paired_tests: a re-test moves every archive entry's score with the best's
archive_size: 10              # agents kept in the archive R (top-k by test return)
learners: "ranked"            # the agents the learning style moves: own
imitate_low: -0.0433          # imitation range a of U(a, b) (Eq. 11)
imitate_high: 0.0433          # imitation range b of U(a, b) (Eq. 11)
imitate_schedule: "constant"  # imitation range over the run: constant
imitate_noise: "absolute"     # imitation change: relative
final_select: 20              # a selection at the budget's end: every archived agent plays this many episodes
hidden: []                    # hidden layer widths of the MLP policy
alpha_max: 1.0                # largest Levy step size (Eq. 10)
test_episodes: 1              # test episodes of each generation's best agent
