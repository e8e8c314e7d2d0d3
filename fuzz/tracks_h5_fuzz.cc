// Fuzzes ReadTracks (tracks.h5; tracks/tracks_io.h). Structure-aware: the input chooses which datasets and
// attributes exist, their element types, ranks, extents (small, or huge and unwritten) and values, and the harness
// writes that file with the HDF5 library; the reader's checks (types, shapes, sizes before allocation, string
// attributes fixed or variable, ASCII or UTF-8) are what is fuzzed, not libhdf5's own parsing of corrupt bytes.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <string>
#include <vector>

#include "fuzz/fuzz_util.h"
#include "tracks/tracks_io.h"

namespace {

const char* const kDatasets[] = {"points",          "visible",     "query_frame", "label",
                                 "visible_per_camera", "frame_numbers", "timestamps_s"};
const char* const kStringAttributes[] = {"tool_version", "command_line", "options_json", "rig_yaml", "episode"};
constexpr int kMaxRank = 4;
constexpr hsize_t kMaxSmallExtent = 6;

hid_t ElementType(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 5)) {
    case 0: return H5Tcopy(H5T_IEEE_F32LE);
    case 1: return H5Tcopy(H5T_IEEE_F64LE);
    case 2: return H5Tcopy(H5T_STD_U8LE);
    case 3: return H5Tcopy(H5T_STD_I32LE);
    case 4: return H5Tcopy(H5T_STD_I64LE);
    default: {
      hid_t type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, 4);
      return type;
    }
  }
}

// A string (variable or fixed length, ASCII or UTF-8), a string array, or an integer attribute.
void WriteAttribute(FuzzedDataProvider& in, hid_t object, const char* name) {
  const int kind = in.ConsumeIntegralInRange(0, 3);
  const hsize_t count = in.ConsumeIntegralInRange<hsize_t>(1, 3);
  hid_t space = kind == 3 ? H5Screate_simple(1, &count, nullptr) : H5Screate(H5S_SCALAR);
  if (kind == 2) {
    const int value = in.ConsumeIntegral<int>();
    hid_t attribute = H5Acreate2(object, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attribute, H5T_NATIVE_INT, &value);
    H5Aclose(attribute);
  } else {
    hid_t type = H5Tcopy(H5T_C_S1);
    const bool variable = kind != 1;
    H5Tset_size(type, variable ? H5T_VARIABLE : 8);
    H5Tset_cset(type, in.ConsumeBool() ? H5T_CSET_UTF8 : H5T_CSET_ASCII);
    std::vector<std::string> values;
    for (hsize_t i = 0; i < (kind == 3 ? count : 1); ++i) values.push_back(in.ConsumeRandomLengthString(16));
    hid_t attribute = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (variable) {
      std::vector<const char*> pointers;
      for (const std::string& v : values) pointers.push_back(v.c_str());
      H5Awrite(attribute, type, pointers.data());
    } else {
      std::string packed;
      for (const std::string& v : values) packed += (v + std::string(8, '\0')).substr(0, 8);
      H5Awrite(attribute, type, packed.data());
    }
    H5Aclose(attribute);
    H5Tclose(type);
  }
  H5Sclose(space);
}

void WriteDataset(FuzzedDataProvider& in, hid_t file, const char* name) {
  hid_t type = ElementType(in);
  const int rank = in.ConsumeIntegralInRange(0, kMaxRank);
  const bool huge = in.ConsumeIntegralInRange(0, 7) == 0;  // declared, never written: chunked, no allocation
  std::vector<hsize_t> dims(rank), chunk(rank, 1);
  hsize_t total = 1;
  for (hsize_t& d : dims) {
    d = huge ? in.ConsumeIntegralInRange<hsize_t>(0, hsize_t{1} << 40) : in.ConsumeIntegralInRange<hsize_t>(0, kMaxSmallExtent);
    total = huge ? 0 : total * d;
  }
  hid_t space = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims.data(), nullptr);
  hid_t properties = H5Pcreate(H5P_DATASET_CREATE);
  if (huge && rank > 0) H5Pset_chunk(properties, rank, chunk.data());
  hid_t dataset = H5Dcreate2(file, name, type, space, H5P_DEFAULT, properties, H5P_DEFAULT);
  if (dataset >= 0 && total > 0 && !huge) {
    std::vector<uint8_t> bytes = in.ConsumeBytes<uint8_t>(total * H5Tget_size(type));
    bytes.resize(total * H5Tget_size(type));
    H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
  }
  if (dataset >= 0 && std::string(name) == "visible_per_camera" && in.ConsumeBool()) {
    WriteAttribute(in, dataset, "camera_names");
  }
  if (dataset >= 0) H5Dclose(dataset);
  H5Pclose(properties);
  H5Sclose(space);
  H5Tclose(type);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  (void)quiet;
  FuzzedDataProvider in(data, size);
  const std::string path = (p4d::fuzz::WorkFolder() / "tracks.h5").string();
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) abort();
  if (in.ConsumeBool()) {  // format_version: an integer (maybe unknown) or a floating-point attribute
    hid_t space = H5Screate(H5S_SCALAR);
    const bool integer = in.ConsumeBool();
    const int version = in.ConsumeIntegralInRange(-1, 3);
    const double version_double = version;
    hid_t attribute = H5Acreate2(file, "format_version", integer ? H5T_STD_I32LE : H5T_IEEE_F64LE, space,
                                 H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attribute, integer ? H5T_NATIVE_INT : H5T_NATIVE_DOUBLE,
             integer ? static_cast<const void*>(&version) : static_cast<const void*>(&version_double));
    H5Aclose(attribute);
    H5Sclose(space);
  }
  for (const char* name : kDatasets) {
    if (in.ConsumeIntegralInRange(0, 3) != 0) WriteDataset(in, file, name);
  }
  for (const char* name : kStringAttributes) {
    if (in.ConsumeBool()) WriteAttribute(in, file, name);
  }
  H5Fclose(file);
  p4d::fuzz::ExpectOnlyInputErrors([&] { p4d::ReadTracks(path); });
  return 0;
}
