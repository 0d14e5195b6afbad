"""The X-bar average with the denominator exactly as the slide prints it.

D_slide = sum_j w_j (X_ij - 1) W'_ij + (X~_i - 1) sum_j w_j W'_ij. With d_i = sum_j w_j
(X_ij - X~_i) W'_ij and s_i = sum_j w_j W'_ij this is d_i - 2 (1 - X~_i) s_i: it agrees
with the derived sign only where s_i = 0 (uniform interior particles). Used by the tests to
show that the jittered lake at rest pins the sign.
"""

import swebench


def slide_sign_xbar(n_i, d_i, s_i, scale_i, x_tilde_i):
    """X-bar = N / (2 D_slide) with the slide's sign of the X~ term."""
    d_slide = d_i - 2.0 * (1.0 - x_tilde_i) * s_i
    if abs(d_slide) <= 1e-12 * scale_i:
        return x_tilde_i
    return 0.5 * n_i / d_slide


@swebench.hookimpl
def swebench_register(registry):
    registry.add_average("slide-sign", slide_sign_xbar, role="xbar", well_balanced=False,
                         reference="the slide 'The theorem' of the talk 'A conservative well-balanced hybrid SPH scheme for the shallow-water model', printed sign")
