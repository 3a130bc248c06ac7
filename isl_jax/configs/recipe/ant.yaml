# Ant under the recipe: facts about the body only, its glide symmetry (the left legs the mirror of the
# right ones half a clock period later; envs/symmetry.py) and the clock it runs on.

clock: [10]        # the controller's clock: periods in steps, N,M,..
symmetry: "glide"  # the policy's symmetry
