"""Explicit time integrators as Shu-Osher coefficients: every stage is a convex combination
of U^n and one explicit Euler step, so that whatever an Euler step keeps under the CFL
condition (h >= 0, the lake at rest, mass) every stage keeps too."""

import swebench

SHU_OSHER = ("Shu & Osher (1988) J. Comput. Phys. 77(2) 439-471; "
             "Gottlieb & Shu (1998) Math. Comp. 67(221) 73-85")

EULER = dict(alpha=(0.0,), beta=(1.0,), order=1)
# U1 = U + dt L(U);  U^{n+1} = 1/2 U + 1/2 (U1 + dt L(U1))  (Heun's method).
SSP_RK2 = dict(alpha=(0.0, 0.5), beta=(1.0, 0.5), order=2)
# U1 = U + dt L(U);  U2 = 3/4 U + 1/4 (U1 + dt L(U1));  U^{n+1} = 1/3 U + 2/3 (U2 + dt L(U2)).
SSP_RK3 = dict(alpha=(0.0, 0.75, 1.0 / 3.0), beta=(1.0, 0.25, 2.0 / 3.0), order=3)


@swebench.hookimpl
def swebench_register(registry):
    registry.add_integrator("euler", **EULER, summary="explicit Euler, one stage (the talk's time stepping)",
                            reference="the talk \"A conservative well-balanced hybrid SPH scheme for the shallow-water model\"; "
                                      "Euler (1768) Institutionum calculi integralis")
    registry.add_integrator("ssp-rk2", **SSP_RK2, reference=SHU_OSHER,
                            summary="two-stage second-order SSP Runge-Kutta (Heun), SSP coefficient 1")
    registry.add_integrator("ssp-rk3", **SSP_RK3, reference=SHU_OSHER,
                            summary="three-stage third-order SSP Runge-Kutta of Shu & Osher, SSP coefficient 1")
