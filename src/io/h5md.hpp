#pragma once
// HDF5 trajectories in the H5MD-1.1-compatible layout of docs/interfaces.md: a writer that
// flushes after every frame and at least every TrajectoryWriter::kRowFlushSeconds of wall time
// for observable rows (a killed run leaves a readable file holding every record flushed
// before), and a reader back into HostFrame. Also small HDF5 helpers shared by checkpoint.cpp.
#include <hdf5.h>

#include <map>
#include <string>
#include <vector>

#include "src/core/frame.hpp"

namespace lfdem {

// The observable names under /observables, in the order of docs/interfaces.md.
const std::vector<std::string>& observable_names();
// Value of a named observable (one of observable_names()).
double observable_value(const Observables& o, const std::string& name);
void set_observable_value(Observables& o, const std::string& name, double v);

namespace h5 {
// Owns one HDF5 identifier (file, group, dataset, dataspace, datatype, attribute, plist).
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  ~Id() { reset(); }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) { reset(); id_ = o.id_; o.id_ = -1; }
    return *this;
  }
  void reset();
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
};
// Silence HDF5's automatic error stack printing (we report our own messages).
void quiet_errors();
// "<what> failed: <reason>" from errno and HDF5's error stack (which it then clears);
// the reason is "no space left on device" for ENOSPC.
std::string last_error(const std::string& what);
// open_failure_reason(path): see src/h5_diagnose.hpp
bool exists(hid_t loc, const std::string& path);  // every component of a/b/c exists
void write_string_attr(hid_t obj, const std::string& name, const std::string& value);
void write_string_array_attr(hid_t obj, const std::string& name,
                             const std::vector<std::string>& values);
void write_int_attr(hid_t obj, const std::string& name, const std::vector<int>& v);
void write_double_attr(hid_t obj, const std::string& name, double v);
// Read back (fixed or variable length strings). Throw std::runtime_error on failure.
std::string read_string_attr(hid_t obj, const std::string& name);
std::vector<long long> read_int_attr(hid_t obj, const std::string& name);
double read_double_attr(hid_t obj, const std::string& name);
// Whole 1D datasets.
void write_vector(hid_t loc, const std::string& name, const std::vector<double>& v);
void write_vector(hid_t loc, const std::string& name, const std::vector<long long>& v);
std::vector<double> read_doubles(hid_t loc, const std::string& path);
std::vector<long long> read_int64s(hid_t loc, const std::string& path);
std::vector<int> read_int32s(hid_t loc, const std::string& path);
std::vector<hsize_t> dims_of(hid_t loc, const std::string& path);
// A dataset of shape dims (row-major; the product of dims must be v.size()).
void write_array(hid_t loc, const std::string& name, const std::vector<double>& v, const std::vector<hsize_t>& dims);
void write_array(hid_t loc, const std::string& name, const std::vector<int>& v, const std::vector<hsize_t>& dims);
// A new group (std::runtime_error naming it when it cannot be created).
Id create_group(hid_t loc, const std::string& name);
}  // namespace h5

// Writes a trajectory. Usage: open (create or append), then write_observables()/write_frame()
// as the run goes. A frame is written and flushed at once. Observable rows are queued and
// written together (one append per dataset, one flush): before the next frame, by flush(),
// move_to() and close() (and so the destructor), when kRowBatch rows are queued, and when the
// oldest queued row is kRowFlushSeconds old. So rows are never reordered against frames, a
// caller that flush()es before its checkpoint has every row up to it on disk, and SIGKILL
// loses at most the rows of the last kRowFlushSeconds (those after the last checkpoint are
// re-run by a restart anyway). Measured: writing and flushing each row alone cost ~1.6 ms per
// row, 12 % of the wall of a run at N = 500 with a row every 0.001 strain (perf/README.md
// "Session 15").
class TrajectoryWriter {
 public:
  TrajectoryWriter() = default;
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  // New file. Refuses (InputError) to replace an existing file unless `force`. The frame gives
  // dim, N, radius, species (time independent); nothing of it is written as a frame.
  void create(const std::string& path, const HostFrame& layout, const std::string& scene_toml,
              const std::string& program_version, bool force);
  // Existing trajectory (continuing a run): checks dim/N, drops every record with step >
  // keep_up_to_step (they are re-written by the continued run), then appends.
  void append(const std::string& path, int dim, int N, long keep_up_to_step);

  // Run identity in /parameters (attrs run_id, scene_hash): who wrote the file.
  void write_identity(const std::string& run_id, const std::string& scene_hash);
  // Frame writes are ordered for a crash or a full disk: the frame's rows, a flush, then
  // /parameters@frames_complete = frames(), a flush. A reader uses no more frames than
  // frames_complete, so a frame cut short is never read (and a later frame never half-read).
  // A failed write throws std::runtime_error "<path>: ... failed: <reason>" and leaves the
  // writer failed(): every later write throws, close() only releases the file.
  // particles, box edges (2D: the y edge is the nominal thickness 2 a_max), contacts
  void write_frame(const HostFrame& f);
  // Rename the open file to `path` (same file system); later messages name `path`.
  void move_to(const std::string& path);
  // one row of every /observables/<name> (queued: see above). A failed write of the queue
  // names the first queued row's step.
  void write_observables(const Observables& o);
  // the queued rows, then H5Fflush
  void flush();
  static constexpr int kRowBatch = 256;
  static constexpr double kRowFlushSeconds = 2.0;
  void close();
  bool is_open() const { return file_.valid(); }
  bool failed() const { return failed_; }
  const std::string& path() const { return path_; }
  long frames() const { return frames_; }
  long observable_rows() const { return obs_rows_; }  // written and queued

 private:
  void open_datasets();
  void check_ok() const;
  [[noreturn]] void fail(const std::string& what);
  void write_frames_complete(long long frames);
  void write_frame_rows(const HostFrame& f);
  void write_queued_rows();
  void clear_queue();
  bool failed_ = false;
  // queued observable rows: step, time, then one value per entry of obs_names_ (the
  // observables the file holds), row-major
  std::vector<long long> q_step_;
  std::vector<double> q_time_, q_val_;
  std::vector<std::string> obs_names_;
  double q_since_ = 0;  // steady-clock seconds of the oldest queued row
  h5::Id file_;
  std::string path_;
  int dim_ = 0, N_ = 0;
  long frames_ = 0, obs_rows_ = 0;
  long long contact_rows_ = 0;
  double y_edge_2d_ = 0;  // 2D: the y edge written to box/edges (2 a_max)
  std::map<std::string, h5::Id> ds_;
};

// Reads a trajectory written by TrajectoryWriter (or a compatible H5MD file). A file that is not
// HDF5, or lacks part of the layout, is an InputError naming the file and what is missing. A
// run killed between records may leave per-frame datasets of different lengths; the reader
// uses the frames present in all of them.
class TrajectoryReader {
 public:
  explicit TrajectoryReader(const std::string& path);
  int dim() const { return dim_; }
  int n() const { return N_; }
  int n_frames() const { return (int)steps_.size(); }
  const std::string& path() const { return path_; }
  const std::string& scene_toml() const { return scene_toml_; }
  const std::string& program_version() const { return version_; }
  // Run identity ("" when the file has none: written before it existed, or by another tool).
  const std::string& run_id() const { return run_id_; }
  const std::string& scene_hash() const { return scene_hash_; }
  // Frames cut off because they were not completely written (frames_complete, damaged
  // contact rows or an unreadable last frame); a note for a warning, "" when none.
  const std::string& damage() const { return damage_; }
  // "warning: <path>: damaged trajectory (<damage>); using its first <T> frames" on stderr
  // when damage() is not empty (for the commands that read whole trajectories).
  void warn_if_damaged() const;
  const std::vector<long long>& frame_steps() const { return steps_; }
  const std::vector<double>& frame_strains() const { return strains_; }
  // Frame t (negative: from the end, -1 = last). Observables of the same step (if written) go
  // into f.obs; f.shear_rate is the shear_rate row of the same step or, where the file has none
  // at that step, of the nearest recorded step. 2D: f.ly = 0 (the stored y edge is nominal).
  void read_frame(int t, HostFrame& f) const;
  HostFrame frame(int t) const {
    HostFrame f;
    read_frame(t, f);
    return f;
  }

  struct Series {
    std::vector<long long> step;
    std::vector<double> time, value;
  };
  // One observable's time series (InputError for an unknown name).
  const Series& observable(const std::string& name) const;
  // false for an observable the file does not hold (written by an older version)
  bool has_observable(const std::string& name) const { return obs_.count(name) > 0; }
  int n_observable_rows() const;

 private:
  std::string path_, scene_toml_, version_, run_id_, scene_hash_, damage_;
  int dim_ = 0, N_ = 0;
  h5::Id file_;
  std::vector<long long> steps_;
  std::vector<double> times_, strains_;
  std::vector<long long> c_start_, c_count_;
  std::vector<double> radius_;
  std::vector<int> species_;
  std::map<std::string, Series> obs_;
};

}  // namespace lfdem
