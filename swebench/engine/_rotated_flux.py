# Template: a 1D flux plugin in the direction of a unit normal (docs/numerics.md, "Two
# dimensions on cells"). Names bound by the generated header: njit, flux.
# Pointwise in (left state, right state, normal), so that any loop can use it: the cell loop
# with the axis normals (1, 0) and (0, 1), a particle loop with the pair normal n_ij.


@njit(cache=True, inline="always")
def rotated_flux(h_l, qx_l, qy_l, h_r, qx_r, qy_r, n_x, n_y, g, dry_tol):
    """The flux (f_h, f_qx, f_qy) through a face of unit normal n from the left state to the
    right one: the 1D flux on (h, q_n) with q_n = q . n, the tangential discharge
    q_t = q . t (t = (-n_y, n_x)) carried by the mass flux with the velocity of the side it
    leaves, and the momentum flux rotated back, f_q = f_n n + f_t t. Rotational invariance
    of the shallow-water equations makes this the flux of the 2D system. With n = (1, 0) the
    arithmetic is the 1D flux's to the bit (q_n = q_x * 1 + q_y * 0 = q_x, f_qx = f_n)."""
    qn_l = qx_l * n_x + qy_l * n_y
    qn_r = qx_r * n_x + qy_r * n_y
    f_h, f_n = flux(h_l, qn_l, h_r, qn_r, g)
    # The tangential velocity is transported: upwind, as the mass flux goes (dry: 0). Both
    # sides' are computed and one selected, not branched on: in water at rest round-off gives
    # f_h a random sign, a branch mispredicted at every other pair (docs/numerics.md, section
    # 20, "The upwind side by selection"); the quotient taken is the same, so are the bits.
    v_l = (qy_l * n_x - qx_l * n_y) / h_l if h_l > dry_tol else 0.0
    v_r = (qy_r * n_x - qx_r * n_y) / h_r if h_r > dry_tol else 0.0
    f_t = f_h * (v_l if f_h > 0.0 else v_r)
    return f_h, f_n * n_x - f_t * n_y, f_n * n_y + f_t * n_x
