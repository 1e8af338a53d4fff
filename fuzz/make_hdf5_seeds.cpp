// Writes the tiny seed files of fuzz/corpus/hdf5/ with granheat's own writer:
//   make_hdf5_seeds OUT_DIR
// (run by hand when the layout changes; the outputs are committed).
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "granheat/io/hdf5_file.hpp"
#include "granheat/scenario/config.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 1;
  }
  const std::string dir = argv[1];
  using granheat::io::Hdf5File;
  {
    // Attributes of every kind on the root, a fixed dataset, an int dataset.
    Hdf5File f = Hdf5File::create(dir + "/attributes_datasets.h5");
    f.set_attribute("/", "granheat_version", "0.1.0");
    f.set_attribute("/", "config", granheat::config_to_toml(granheat::Config{}));
    f.set_attribute("/", "kappa", 1e-3);
    f.set_attribute("/", "count", std::int64_t{3});
    const std::vector<double> xyz{0.0, 0.5, 1.0, 1.5, 2.0, 2.5};
    const std::vector<std::int64_t> ids{0, 1};
    f.write_dataset("/snap/positions", xyz, {2, 3});
    f.write_dataset("/snap/ids", ids, {2});
    f.write_dataset("/scalar", std::vector<double>{42.0}, {});
    f.set_attribute("/snap", "time", 0.25);
    f.set_attribute("/snap", "name", "first");
  }
  {
    // Chunked, extendable time series as the output writer makes them.
    Hdf5File f = Hdf5File::create(dir + "/timeseries.h5");
    for (int t = 0; t < 3; ++t) {
      const double v = 0.1 * t;
      f.append_row("/timeseries/strain", std::vector<double>{v}, {});
    }
    f.set_attribute("/", "normal_stress", 1e-3);
  }
  {
    Hdf5File f = Hdf5File::create(dir + "/empty.h5");
  }
  return 0;
}
