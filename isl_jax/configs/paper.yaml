# The paper preset: the literal reading of the paper's text (docs/design.md). No task has an entry.

pop: 10                       # population size P
split: [5, 3, 2]              # learn,imitate,self-study: counts summing to --pop, or fractions summing to 1
clip: 1.5                     # clamp factor on best's per-layer bounds
p_full: 0.5                   # imitation: probability of perturbing every parameter
centre_step: 0.0              # the styles follow a centre that moves, after every generation, by this x the direction its ...
pair_top: 0                   # with centre_step: only the N pairs with the highest max(f+, f-) enter the estimate
train_horizon: 0              # training and test episodes end after this many steps (0: the episode limit)
clock: []                     # the controller's clock: periods in steps, N,M,..
test_centre: false            # with centre_step: each generation tests the centre after its move
pair_starts: false            # with centre_step and common keys: each antithetic imitation pair meets a start state of its own
step_tests: 0                 # with centre_step: the learners test N strides of 1/2 to 2 times the centre's last move ...
pair_std: "all"               # the fitness spread the pairs' estimate is divided by: all
alpha_schedule: "cos_p2"      # Eq. 10 reading: cos_p2 = cos(pi/2 p^2), cos2 = cos(pi/2 p)^2
param: "plain"                # theta -> weights: plain (w = theta, the paper) or fan_in (w = gain * theta / sqrt(fan_in))
hidden_gain: 1.0              # fan_in: gain of the hidden layers
output_gain: 1.0              # fan_in: gain of the output heads
init_scale: 1.0               # std of the initial N(0, s^2) sampling of theta
noise: "state"                # training action noise: state (log-variance head), bounded (std in [0.01, 0.5]) or none
normalize_obs: false          # normalise observations by running statistics of the training episodes (true/false)
common_keys: false            # every agent of a generation meets the same start states and noise (true/false)
episodes: 1                   # training episodes per agent
retest: false                 # re-test the archived best every generation
paired_tests: false           # with retest: the generation's best and the archived best are tested on the same start states ...
paired_shift: true            # with paired_tests: a re-test moves every archive entry's score with the best's
archive_size: 1               # agents kept in the archive R (top-k by test return)
learners: "own"               # the agents the learning style moves: own
imitate_low: -1.0             # imitation range a of U(a, b) (Eq. 11)
imitate_high: 1.0             # imitation range b of U(a, b) (Eq. 11)
imitate_schedule: "constant"  # imitation range over the run: constant
imitate_noise: "relative"     # imitation change: relative
reward_shift: 0.0             # training fitness: subtract this from every step's reward of training and test episodes
final_select: 0               # a selection at the budget's end: every archived agent plays this many episodes
hidden: [64, 64]              # hidden layer widths of the MLP policy
alpha_max: 0.1                # largest Levy step size (Eq. 10)
test_episodes: 5              # test episodes of each generation's best agent
