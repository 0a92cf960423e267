#pragma once
// `lfdem sweep collect DIR`: one row per state point of a sweep folder (see sweep.hpp) and the
// state-diagram lines, written as DIR/sweep.csv, DIR/sweep_lines.csv and DIR/sweep.h5.
//
// Per point (finished points only; others are listed with their state and NaN values):
//  * the window: samples with strain >= from_strain (the manifest's, or --from-strain) up to
//    the last one; eta_r (= /observables/viscosity), <gammadot> and Z (frictional contacts per
//    particle, the run's observable) with block standard errors (10 blocks);
//  * stationarity of eta_r over the window (MSER-5 truncation and a trend test on block means,
//    analysis/statistics.hpp): a column `stationary` (1/0) and a warning on stderr naming the
//    point when it fails;
//  * from the point's analysis (analysis.h5 if it was made with the same window, else computed
//    here and written): Z_net, every m_rig reading (member, interior, allnbr_rigid, isolated)
//    with its std over frames and chi_rig with a moving-block bootstrap error, N_C, largest
//    cluster, f_perc (k >= 3 in 2D; k >= 4, 5 in 3D), r0_vx, r0_vz, std and excess kurtosis of
//    omega~, std of omega', near-contact C_omega.
// The lines (stress-controlled points only, analysis/state_diagram.hpp), per stress: phi_J with
// its error and the smallest jammed phi, the DST onset line, and phi_c for every m_rig reading
// ("no peak in range" where chi_rig has no interior peak).
namespace lfdem {

int sweep_collect_main(int argc, char** argv);

}  // namespace lfdem
