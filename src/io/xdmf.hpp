#pragma once
// XDMF 3 description of an lfdem trajectory, so that ParaView opens TRAJ.h5 as particles with
// its Xdmf3 readers ("Xdmf3 Reader S/T", what ParaView picks for .xdmf). Frames are HDF5
// hyperslabs in Xdmf3's "FILE:PATH|start:stride:count:dataspace" syntax, which the legacy
// "XDMF Reader" (Xdmf2) does not read.
//
// Contract of write_xdmf(traj, xdmf, analysis):
//  * `traj` is an lfdem HDF5 trajectory (docs/interfaces.md); it is opened read-only (it must not
//    be open for writing in this process). A missing file or dataset is an InputError naming it.
//  * The XDMF holds one temporal collection with one grid per frame present in every per-frame
//    dataset (TrajectoryReader::n_frames()); <Time> of each grid = the frame's strain
//    (/contacts/strain). Each grid: Polyvertex topology of N points, XYZ geometry = the
//    frame's row of /particles/all/position/value (2D: y = 0), and node attributes
//    `velocity` and `omega` (vectors, rows of velocity/angular_velocity), `radius` and `species`
//    (time independent), connectivity /particles/all/id (inline 0..N-1 for older files), and
//    with `analysis` non-empty `rigid_label` (int, −1 = in no rigid cluster) from ANALYSIS.h5
//    /frames/rigid_label [n, N], rows matched to frames by /frames/step; frames that were not
//    analysed get −1 everywhere. No item is shared between grids (ParaView's Xdmf3 reader
//    releases an item's data after its first use). An analysis file whose N
//    differs, or none of whose steps is a trajectory frame, is an InputError.
//  * The XDMF refers to the HDF5 files by path: the bare file name when the HDF5 file sits in the
//    XDMF file's directory (so the pair can be moved together), otherwise the absolute path; a
//    path holding ':' or '|' is an InputError (Xdmf3 splits at them). ParaView resolves a bare
//    name against the directory of the XDMF path it was given: open it as DIR/TRAJ.xdmf (the GUI
//    does; in pvpython give "./TRAJ.xdmf" or an absolute path, not a bare "TRAJ.xdmf").
//  * Writes `xdmf` (replacing it) and returns the number of frames described.
#include <string>

namespace lfdem {

int write_xdmf(const std::string& traj_path, const std::string& xdmf_path,
               const std::string& analysis_path = "");

// TRAJ.h5 (or .hdf5) -> TRAJ.xdmf; any other name gets ".xdmf" appended.
std::string xdmf_path_for(const std::string& traj_path);

}  // namespace lfdem
