#include "tracks/sim/sim_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include <H5Cpp.h>
#include <tinyxml2.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text_lines.h"
#include "tracks/sim/sim_internal.h"

namespace p4d {
namespace fs = std::filesystem;

namespace {

bool IsHdf5Path(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  return ext == ".hdf5" || ext == ".h5";
}

std::string ReadStringAttribute(const H5::H5Object& object, const std::string& where, const char* name) {
  if (!object.attrExists(name)) throw InputError(where, name, "a string attribute holding the MJCF", "none");
  H5::Attribute attribute = object.openAttribute(name);
  H5::DataType type = attribute.getDataType();
  if (type.getClass() != H5T_STRING) throw InputError(where, name, "a string attribute", "another type");
  std::string value;
  attribute.read(type, value);
  return value;
}

std::string DemoGroup(int demo) { return "data/demo_" + std::to_string(demo); }

// Resolves the file attributes of an MJCF tree to absolute paths and inlines <include> elements, so that the
// result compiles from memory. Missing files are collected rather than thrown one at a time.
class AssetResolver {
 public:
  AssetResolver(std::string model_where, fs::path model_dir, std::vector<std::string> roots)
      : where_(std::move(model_where)), model_dir_(std::move(model_dir)), roots_(std::move(roots)) {}

  void Resolve(tinyxml2::XMLDocument* document, int depth = 0) {
    tinyxml2::XMLElement* root = document->RootElement();
    if (root == nullptr) throw InputError(where_, "MJCF", "an XML document with a root element", "none");
    if (depth == 0) ReadCompilerDirs(root);
    ResolveElement(root, document, depth);
  }

  void ThrowIfMissing() const {
    if (missing_.empty()) return;
    std::string searched = model_dir_.string();
    for (const std::string& root : roots_) searched += ", " + root;
    std::string files;
    for (const std::string& file : missing_) files += (files.empty() ? "" : ", ") + file;
    throw InputError(where_ + ": asset files not found: " + files + " (searched: " + searched +
                     "; add folders with --asset-roots)");
  }

 private:
  void ReadCompilerDirs(tinyxml2::XMLElement* root) {
    for (tinyxml2::XMLElement* compiler = root->FirstChildElement("compiler"); compiler != nullptr;
         compiler = compiler->NextSiblingElement("compiler")) {
      if (const char* dir = compiler->Attribute("assetdir")) mesh_dir_ = texture_dir_ = dir;
      if (const char* dir = compiler->Attribute("meshdir")) mesh_dir_ = dir;
      if (const char* dir = compiler->Attribute("texturedir")) texture_dir_ = dir;
      if (compiler->Attribute("strippath")) strip_path_ = compiler->BoolAttribute("strippath");
      // Every path is absolute after resolution: the directories must no longer apply.
      compiler->DeleteAttribute("assetdir");
      compiler->DeleteAttribute("meshdir");
      compiler->DeleteAttribute("texturedir");
      compiler->DeleteAttribute("strippath");
    }
  }

  void ResolveElement(tinyxml2::XMLElement* element, tinyxml2::XMLDocument* document, int depth) {
    for (tinyxml2::XMLElement* child = element->FirstChildElement(); child != nullptr;) {
      tinyxml2::XMLElement* next = child->NextSiblingElement();
      if (std::strcmp(child->Name(), "include") == 0) {
        Inline(child, element, document, depth);
      } else {
        ResolveFileAttributes(child);
        ResolveElement(child, document, depth);
      }
      child = next;
    }
  }

  void Inline(tinyxml2::XMLElement* include, tinyxml2::XMLElement* parent, tinyxml2::XMLDocument* document,
              int depth) {
    const char* file = include->Attribute("file");
    if (file == nullptr) throw InputError(where_, "include", "a file attribute", "none");
    if (depth > 16) throw InputError(where_, "include", "at most 16 nested includes", "deeper nesting");
    const std::string path = Find(file, "");
    if (path.empty()) {
      missing_.push_back(file);
      parent->DeleteChild(include);
      return;
    }
    tinyxml2::XMLDocument included;
    if (included.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
      throw InputError(path, "XML", "a well-formed MJCF include", included.ErrorStr());
    }
    Resolve(&included, depth + 1);
    tinyxml2::XMLNode* anchor = include;
    for (const tinyxml2::XMLElement* child = included.RootElement()->FirstChildElement(); child != nullptr;
         child = child->NextSiblingElement()) {
      tinyxml2::XMLNode* copy = child->DeepClone(document);
      parent->InsertAfterChild(anchor, copy);
      anchor = copy;
    }
    parent->DeleteChild(include);
  }

  void ResolveFileAttributes(tinyxml2::XMLElement* element) {
    const std::string name = element->Name();
    const std::string& dir = name == "texture" ? texture_dir_ : mesh_dir_;
    for (const tinyxml2::XMLAttribute* attribute = element->FirstAttribute(); attribute != nullptr;
         attribute = attribute->Next()) {
      const std::string key = attribute->Name();
      if (key.rfind("file", 0) != 0) continue;  // file, fileright, fileleft, ... (cube textures)
      std::string value = attribute->Value();
      if (strip_path_) value = fs::path(value).filename().string();
      const std::string path = Find(value, dir);
      if (path.empty()) {
        missing_.push_back(value);
      } else {
        element->SetAttribute(key.c_str(), path.c_str());
      }
    }
  }

  // The first existing candidate: the path itself (absolute, or relative to the model folder and the asset
  // folder), then each trailing part of it below each root. Empty when none exists.
  std::string Find(const std::string& file, const std::string& dir) const {
    const fs::path path(file);
    std::vector<fs::path> candidates;
    if (path.is_absolute()) {
      candidates.push_back(path);
    } else {
      candidates.push_back(model_dir_ / dir / path);
      candidates.push_back(model_dir_ / path);
    }
    std::vector<fs::path> parts(path.begin(), path.end());
    if (!parts.empty() && parts.front() == path.root_path()) parts.erase(parts.begin());
    for (const std::string& root : roots_) {
      for (size_t first = 0; first < parts.size(); ++first) {
        fs::path tail;
        for (size_t i = first; i < parts.size(); ++i) tail /= parts[i];
        candidates.push_back(fs::path(root) / tail);
      }
    }
    for (const fs::path& candidate : candidates) {
      std::error_code error;
      if (fs::is_regular_file(candidate, error)) return fs::absolute(candidate).lexically_normal().string();
    }
    return "";
  }

  std::string where_;
  fs::path model_dir_;
  std::vector<std::string> roots_;
  std::string mesh_dir_, texture_dir_;
  bool strip_path_ = false;
  std::vector<std::string> missing_;
};

}  // namespace

SimModel::SimModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SimModel::~SimModel() = default;

std::unique_ptr<SimModel> SimModel::Load(const std::string& path, const SimModelOptions& options) {
  options.Check();
  for (const std::string& root : options.asset_roots) {
    if (!fs::is_directory(root)) throw InputError(root, "--asset-roots", "an existing folder", "no such folder");
  }
  std::string xml;
  std::string where = path;
  if (IsHdf5Path(path)) {
    if (!fs::exists(path)) throw InputError(path, "file", "a robomimic HDF5 file", "no such file");
    H5::Exception::dontPrint();
    try {
      H5::H5File file(path, H5F_ACC_RDONLY);
      const std::string group_name = DemoGroup(options.demo);
      if (!file.nameExists("data") || !file.nameExists(group_name)) {
        throw InputError(path, group_name, "a robomimic demo group", "none");
      }
      where = path + ":" + group_name;
      xml = ReadStringAttribute(file.openGroup(group_name), where, "model_file");
    } catch (const H5::Exception& error) {
      throw InputError(path, "HDF5", "a readable HDF5 file", error.getDetailMsg());
    }
  } else {
    xml = ReadFileToString(path);
  }

  tinyxml2::XMLDocument document;
  if (document.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw InputError(where, "XML", "a well-formed MJCF document", document.ErrorStr());
  }
  AssetResolver resolver(where, fs::absolute(path).parent_path(), options.asset_roots);
  resolver.Resolve(&document);
  resolver.ThrowIfMissing();
  tinyxml2::XMLPrinter printer;
  document.Print(&printer);
  const std::string resolved(printer.CStr());

  // MuJoCo 2.2 compiles from a file or from its virtual file system; the resolved text goes through the latter.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* vfs_name = "p4d_model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), vfs_name, static_cast<int>(resolved.size())) != 0) {
    throw InternalError("MuJoCo VFS: cannot make an in-memory model file");
  }
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), vfs_name)], resolved.data(), resolved.size());
  char error[1024] = "";
  mjModel* model = mj_loadXML(vfs_name, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (model == nullptr) throw InputError(where, "MJCF", "a model MuJoCo compiles", error);

  auto impl = std::make_unique<Impl>();
  impl->model = model;
  impl->data = mj_makeData(model);
  impl->source = path;
  mj_forward(impl->model, impl->data);
  return std::unique_ptr<SimModel>(new SimModel(std::move(impl)));
}

const std::string& SimModel::source() const { return impl_->source; }
int SimModel::nq() const { return impl_->model->nq; }
int SimModel::nv() const { return impl_->model->nv; }
double SimModel::timestep_s() const { return impl_->model->opt.timestep; }
int SimModel::num_cameras() const { return impl_->model->ncam; }
int SimModel::num_bodies() const { return impl_->model->nbody; }

namespace {
std::string NameOr(const mjModel* model, int type, int id, const char* prefix) {
  const char* name = mj_id2name(model, type, id);
  return name != nullptr && name[0] != '\0' ? std::string(name) : prefix + std::to_string(id);
}
}  // namespace

std::string SimModel::camera_name(int camera) const { return NameOr(impl_->model, mjOBJ_CAMERA, camera, "camera"); }
std::string SimModel::body_name(int body) const { return NameOr(impl_->model, mjOBJ_BODY, body, "body"); }
std::string SimModel::joint_name(int joint) const { return NameOr(impl_->model, mjOBJ_JOINT, joint, "joint"); }
int SimModel::FindBody(const std::string& name) const { return mj_name2id(impl_->model, mjOBJ_BODY, name.c_str()); }
int SimModel::FindCamera(const std::string& name) const {
  return mj_name2id(impl_->model, mjOBJ_CAMERA, name.c_str());
}
int SimModel::FindJoint(const std::string& name) const { return mj_name2id(impl_->model, mjOBJ_JOINT, name.c_str()); }

void SimModel::SetState(const SimStateSequence& states, int t) {
  const mjModel* m = impl_->model;
  mjData* d = impl_->data;
  P4D_CHECK(states.nq == m->nq && states.nv == m->nv, "state sequence of another model");
  P4D_CHECK(t >= 0 && t < states.size(), "state index out of range");
  std::copy_n(&states.qpos[static_cast<size_t>(t) * m->nq], m->nq, d->qpos);
  std::copy_n(&states.qvel[static_cast<size_t>(t) * m->nv], m->nv, d->qvel);
  d->time = states.time_s[t];
  mj_forward(m, d);
}

void SimModel::SetPositions(const double* qpos, double time_s) {
  const mjModel* m = impl_->model;
  mjData* d = impl_->data;
  std::copy_n(qpos, m->nq, d->qpos);
  std::fill_n(d->qvel, m->nv, 0.0);
  d->time = time_s;
  mj_kinematics(m, d);
}

Eigen::Isometry3d SimModel::WorldFromBody(int body) const {
  P4D_CHECK(body >= 0 && body < impl_->model->nbody, "body id out of range");
  return PoseFromMujoco(impl_->data->xpos + 3 * body, impl_->data->xmat + 9 * body);
}

namespace {

// Fills `states` from rows of `width` values; the width decides between [time, qpos, qvel] and qpos rows.
void AppendRow(const std::string& where, const std::string& row, const std::vector<double>& values, const SimModel& model,
               SimStateSequence* states) {
  const int nq = model.nq(), nv = model.nv();
  const size_t full = 1 + nq + nv;
  for (double value : values) {
    if (!std::isfinite(value)) throw InputError(where, row, "finite numbers", "NaN or inf");
  }
  if (values.size() == full) {
    states->time_s.push_back(values[0]);
    states->qpos.insert(states->qpos.end(), values.begin() + 1, values.begin() + 1 + nq);
    states->qvel.insert(states->qvel.end(), values.begin() + 1 + nq, values.end());
  } else if (values.size() == static_cast<size_t>(nq)) {
    states->time_s.push_back(states->size() * model.timestep_s());
    states->qpos.insert(states->qpos.end(), values.begin(), values.end());
    states->qvel.insert(states->qvel.end(), nv, 0.0);
  } else {
    throw InputError(where, row,
                     std::to_string(full) + " values [time, qpos(" + std::to_string(nq) + "), qvel(" +
                         std::to_string(nv) + ")] or " + std::to_string(nq) + " qpos values",
                     std::to_string(values.size()) + " values");
  }
}

std::vector<double> ReadMatrix(const H5::DataSet& dataset, const std::string& where, hsize_t* rows, hsize_t* cols) {
  H5::DataSpace space = dataset.getSpace();
  if (space.getSimpleExtentNdims() != 2) throw InputError(where, "shape", "a 2-D dataset [T, width]", "another rank");
  hsize_t dims[2];
  space.getSimpleExtentDims(dims);
  if (dataset.getTypeClass() != H5T_FLOAT) throw InputError(where, "type", "floating point", "another type");
  std::vector<double> values(dims[0] * dims[1]);
  dataset.read(values.data(), H5::PredType::NATIVE_DOUBLE);
  *rows = dims[0];
  *cols = dims[1];
  return values;
}

}  // namespace

SimStateSequence ReadSimStates(const std::string& path, const SimModel& model, int demo) {
  SimStateSequence states;
  states.nq = model.nq();
  states.nv = model.nv();
  if (IsHdf5Path(path)) {
    if (!fs::exists(path)) throw InputError(path, "file", "an HDF5 state file", "no such file");
    H5::Exception::dontPrint();
    try {
      H5::H5File file(path, H5F_ACC_RDONLY);
      const std::string group = DemoGroup(demo);
      std::vector<std::string> candidates;
      if (file.nameExists("data") && file.nameExists(group)) candidates = {group + "/states", group + "/qpos"};
      candidates.push_back("qpos");
      std::string name;
      for (const std::string& candidate : candidates) {
        if (file.nameExists(candidate)) {
          name = candidate;
          break;
        }
      }
      if (name.empty()) throw InputError(path, group + "/states", "a states or qpos dataset", "none");
      hsize_t rows = 0, cols = 0;
      const std::vector<double> values = ReadMatrix(file.openDataSet(name), path + ":" + name, &rows, &cols);
      for (hsize_t r = 0; r < rows; ++r) {
        AppendRow(path + ":" + name, "row " + std::to_string(r), {values.begin() + r * cols, values.begin() + (r + 1) * cols},
                  model, &states);
      }
      if (file.nameExists("data") && file.nameExists(group) && file.nameExists(group + "/actions")) {
        const std::vector<double> actions =
            ReadMatrix(file.openDataSet(group + "/actions"), path + ":" + group + "/actions", &rows, &cols);
        if (static_cast<int>(rows) != states.size()) {
          throw InputError(path, group + "/actions", std::to_string(states.size()) + " rows (one per state)",
                           std::to_string(rows));
        }
        states.action_dim = static_cast<int>(cols);
        states.actions = actions;
      }
    } catch (const H5::Exception& error) {
      throw InputError(path, "HDF5", "a readable HDF5 file", error.getDetailMsg());
    }
  } else {
    ForEachDataLine(path, [&](int line_number, const std::string& line) {
      AppendRow(path, "line " + std::to_string(line_number), ParseNumbers(path, line_number, line), model, &states);
    });
  }
  if (states.size() == 0) throw InputError(path, "states", "at least one state", "none");
  for (int t = 1; t < states.size(); ++t) {
    if (!(states.time_s[t] > states.time_s[t - 1])) {
      throw InputError(path, "time of row " + std::to_string(t), "increasing times",
                       std::to_string(states.time_s[t]) + " after " + std::to_string(states.time_s[t - 1]));
    }
  }
  return states;
}

void WriteSimStatesCsv(const SimStateSequence& states, const std::string& path) {
  std::ostringstream out;
  out << std::setprecision(17);
  out << "# time, qpos[" << states.nq << "], qvel[" << states.nv << "]\n";
  for (int t = 0; t < states.size(); ++t) {
    out << states.time_s[t];
    for (int i = 0; i < states.nq; ++i) out << ',' << states.qpos[static_cast<size_t>(t) * states.nq + i];
    for (int i = 0; i < states.nv; ++i) out << ',' << states.qvel[static_cast<size_t>(t) * states.nv + i];
    out << '\n';
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace p4d
