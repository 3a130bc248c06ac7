"""The controller's symmetry: a policy made to act on a mirrored state as the mirror of its action.

Ant's legs sit at (+-0.2, +-0.2) about the torso and it runs along +x, so the plane y = 0 maps the robot
onto itself: leg 1 (+x, +y) onto leg 4 (+x, -y), leg 2 (-x, +y) onto leg 3 (-x, -y). Under that mirror a
hip's angle (its axis z, an axial vector) changes sign, an ankle's does not (ankle 1's axis (-1, 1, 0)
mirrors onto ankle 4's (1, 1, 0)); the torso's quaternion (w, x, y, z) becomes (w, -x, y, -z), its
velocity (vx, -vy, vz) and its angular velocity (-wx, wy, -wz). ``tables`` gives, for the observation and
for the action, the index each entry is read from and its sign: ``mirrored[i] = sign[i] * x[perm[i]]``.

``"mirror"``: the left and right legs act as mirror images at the same time (a bound); the clock's sin and
cos are left as they are. ``"glide"``: the mirror half a clock period later (a trot or pace: a leg does
what its mirror did half a period before); the clock's sin and cos change sign, so it needs one clock of
an even period. The policy ``g(x) = (f(x) + P_a f(P_o x)) / 2`` then meets ``g(P_o x) = P_a g(x)`` for any
network ``f`` (``Policy.act``): half of what a search has to find is given.
"""

from __future__ import annotations

MODES = ("mirror", "glide")

# brax's ant: obs = q[2:] (z, quaternion, hip_1, ankle_1, .., hip_4, ankle_4) + qd (v, w, the 8 joints'),
# actuators hip_4, ankle_4, hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3.
_ANT_JOINTS = ((0, 6, -1), (1, 7, 1), (2, 4, -1), (3, 5, 1))  # (joint, its mirror, sign) in q's leg order
_ANT_ACTIONS = ((0, 2, -1), (1, 3, 1), (4, 6, -1), (5, 7, 1))  # actuator pairs (hip_4 <-> hip_1, ...)


def _pairs(size: int, pairs, offset: int = 0):
    perm, sign = list(range(size)), [1] * size
    for a, b, s in pairs:
        perm[a], perm[b], sign[a], sign[b] = b, a, s, s
    return [p + offset for p in perm], sign


def tables(env_name: str, mode: str, clock: tuple = ()) -> tuple:
    """``(obs_perm, obs_sign, act_perm, act_sign)`` (tuples) of ``mode`` on ``env_name`` observed with a
    clock of ``clock`` periods (``envs.clock``, joined after the task's observation)."""
    if mode not in MODES:
        raise ValueError(f"unknown symmetry {mode!r}; valid: {', '.join(MODES)}")
    if env_name != "ant":
        raise ValueError(f"symmetry {mode!r} is defined for ant only, not {env_name!r}")
    if mode == "glide" and (len(clock) != 1 or clock[0] % 2):
        raise ValueError(f"symmetry 'glide' shifts the clock by half its period: it needs one clock of an even "
                         f"period, got {tuple(clock)!r}")
    joints_perm, joints_sign = _pairs(8, _ANT_JOINTS)
    obs_perm = [0, 1, 2, 3, 4] + [5 + p for p in joints_perm] + [13, 14, 15, 16, 17, 18] + [19 + p for p in joints_perm]
    obs_sign = [1, 1, -1, 1, -1] + joints_sign + [1, -1, 1, -1, 1, -1] + joints_sign
    n = len(obs_perm)
    clock_sign = -1 if mode == "glide" else 1
    for i in range(2 * len(clock)):
        obs_perm.append(n + i)
        obs_sign.append(clock_sign)
    act_perm, act_sign = _pairs(8, _ANT_ACTIONS)
    return tuple(obs_perm), tuple(float(s) for s in obs_sign), tuple(act_perm), tuple(float(s) for s in act_sign)
