// The patient parameter block (include/kneectl/params_blob.h, format 2), host side.
//   params_blob_test                      unit checks: CRC-32 check value, round
//                                         trips, every field carried, every
//                                         corruption refused with its code
//   (the CONFIG modes take trailing key=value overrides, as knee_sim --set)
//   params_blob_test --check-export BLOB CONFIG
//                                         BLOB (knee_sim --export-params) reads
//                                         back to CONFIG's params and options,
//                                         and writing those again gives the same bytes
//   params_blob_test --make-bad KIND IN OUT
//                                         a refused variant of IN for the
//                                         firmware tests: KIND = payload_crc,
//                                         format_version, format_v1, struct_size, api_version
//   params_blob_test --write-bench CONFIG OUT
//                                         the firmware bench's patient record
//                                         (firmware/include/kneectl_fw/bench_patient.hpp)
//                                         of CONFIG's plant, after CONFIG's block
//   params_blob_test --compare-run CONFIG FW_OUTPUT
//                                         the host float run of CONFIG's block
//                                         (the C API on the bench's plant)
//                                         against fw_rt_bench's samples, and
//                                         the host double run against the
//                                         host float run
//   params_blob_test --corrupt-bench IN OUT
//                                         IN (a bench record) with one byte
//                                         flipped, so its CRC fails
// Exit 0 when every check holds, 1 otherwise, 2 on usage or I/O errors.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "capi/params_export.hpp"
#include "config/config_loader.hpp"
#include "kneectl/closed_loop.hpp"
#include "kneectl/kneectl.h"
#include "kneectl/kneectl_fields.hpp"
#include "kneectl/params_blob.h"
#include "kneectl_fw/bench_patient.hpp"
#include "sim/seeded_rng.hpp"

namespace {

int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s  %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

using Bytes = std::vector<unsigned char>;

bool read_file(const char* path, Bytes& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

bool write_file(const char* path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  return static_cast<bool>(out);
}

void put_u32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(v >> (8 * i));
}
void put_u16(Bytes& b, std::size_t at, std::uint32_t v) {
  b[at] = static_cast<unsigned char>(v);
  b[at + 1] = static_cast<unsigned char>(v >> 8);
}
// Recomputes both CRCs, so that only the intended field is wrong.
void reseal(Bytes& b) {
  const std::size_t payload = b.size() - KNEECTL_PARAMS_BLOB_HEADER_SIZE;
  put_u32(b, 16, kneectl_crc32(0, b.data() + KNEECTL_PARAMS_BLOB_HEADER_SIZE, payload));
  put_u32(b, 20, kneectl_crc32(0, b.data(), 20));
}

struct Config {
  kneectl_params p;
  kneectl_options o;
};
Config defaults() {
  Config c;
  std::memset(&c, 0, sizeof c);
  kneectl_default_params(&c.p);
  kneectl_default_options(&c.o);
  return c;
}

Bytes blob_of(const Config& c) {
  Bytes b(KNEECTL_PARAMS_BLOB_SIZE);
  std::size_t n = 0;
  if (kneectl_params_blob_write(&c.p, &c.o, b.data(), b.size(), &n) != KNEECTL_BLOB_OK || n != b.size()) b.clear();
  return b;
}

kneectl_blob_error read(const Bytes& b, Config& c) { return kneectl_params_blob_read(b.data(), b.size(), &c.p, &c.o); }

// This test's own walk over kneectl_fields.hpp's lists (not the block's):
// visit(name, field) for every field of kneectl_params and kneectl_options.
#define BLOB_TEST_PARAM(c, cpp) visit(#c, cfg.p.c);
#define BLOB_TEST_SAFETY(type, name) visit("safety." #name, cfg.p.safety.name);
#define BLOB_TEST_OPTION(c, cpp) visit("options." #c, cfg.o.c);
template <typename C, typename Visit>
void each_field(C& cfg, Visit&& visit) {
  KNEECTL_PARAMS_FIELDS(BLOB_TEST_PARAM)
  KNEECTL_SAFETY_PARAMS_FIELDS(BLOB_TEST_SAFETY)
#define KNEECTL_OPTION_X BLOB_TEST_OPTION
  KNEECTL_OPTIONS_FIELDS(BLOB_TEST_OPTION)
#undef KNEECTL_OPTION_X
}
#undef BLOB_TEST_PARAM
#undef BLOB_TEST_SAFETY
#undef BLOB_TEST_OPTION

// Field-wise equality, bit for bit (NaN-safe, padding-free).
bool same_fields(const Config& a, const Config& b, std::string* first_difference = nullptr) {
  std::vector<std::pair<std::string, std::uint64_t>> bits_a, bits_b;
  const auto collect = [](std::vector<std::pair<std::string, std::uint64_t>>& out) {
    return [&out](const char* name, const auto& v) {
      using T = std::remove_cvref_t<decltype(v)>;
      std::uint64_t bits = 0;
      if constexpr (std::is_same_v<T, float>) {
        bits = std::bit_cast<std::uint32_t>(v);
      } else {
        bits = static_cast<std::uint64_t>(v);
      }
      out.emplace_back(name, bits);
    };
  };
  each_field(a, collect(bits_a));
  each_field(b, collect(bits_b));
  for (std::size_t i = 0; i < bits_a.size(); ++i)
    if (bits_a[i].second != bits_b[i].second) {
      if (first_difference != nullptr) *first_difference = bits_a[i].first;
      return false;
    }
  return a.p.struct_size == b.p.struct_size && a.o.struct_size == b.o.struct_size;
}

// The `which`-th other value for v: one step up, one step down, then (for
// floats) −v (−0 for 0), a finite 1000 for ±∞, v/2 and 2v; false when there
// is no such value. Some field has a valid one among them.
constexpr int kAlternatives = 6;
template <typename T>
bool nudge(T& v, int which) {
  if constexpr (std::is_same_v<T, float>) {
    constexpr float inf = std::numeric_limits<float>::infinity();
    float n = v;
    switch (which) {
      case 0: n = std::nextafter(v, inf); break;
      case 1: n = std::nextafter(v, -inf); break;
      case 2: n = -v; break;
      case 3: n = std::isinf(v) ? 1000.0f : v; break;
      case 4: n = v / 2.0f; break;
      default: n = v * 2.0f; break;
    }
    if (std::bit_cast<std::uint32_t>(n) == std::bit_cast<std::uint32_t>(v) || std::isnan(n)) return false;
    v = n;
  } else {
    if (which > 1 || (which == 1 && v == 0)) return false;
    v = which == 0 ? static_cast<T>(v + 1u) : static_cast<T>(v - 1u);
  }
  return true;
}

// Every field of the lists reaches the block: for each one alone, a valid
// value other than the default (nudge()) is written, changes the blob, and
// reads back. A field the block did not carry reads back as the default.
void every_field_carried() {
  const Config base = defaults();
  const Bytes base_blob = blob_of(base);
  std::size_t fields = 0, carried = 0;
  std::string missing;
  std::size_t index = 0;
  each_field(base, [&](const char* name, const auto&) {
    const std::size_t target = index++;
    ++fields;
    bool ok = false;
    for (int which = 0; which < kAlternatives; ++which) {
      Config c = base;
      std::size_t i = 0;
      bool moved = false;
      each_field(c, [&](const char*, auto& v) {
        if (i++ == target) moved = nudge(v, which);
      });
      if (!moved) continue;
      const Bytes b = blob_of(c);
      if (b.empty()) continue;  // not valid that way: try the other
      Config back = defaults();
      ok = b != base_blob && read(b, back) == KNEECTL_BLOB_OK && same_fields(back, c);
      break;
    }
    if (ok) {
      ++carried;
    } else {
      missing += std::string(" ") + name;
    }
  });
  check(fields == carried, "every one of the " + std::to_string(fields) +
                               " fields of kneectl_params and kneectl_options reaches the block and reads back (" +
                               std::to_string(carried) + ")" + (missing.empty() ? "" : ": not" + missing));
}

// Random valid values (random draws the C API validates) survive options ->
// block -> options bit for bit, and the block is the same bytes when rewritten.
void random_round_trips() {
  std::uint64_t seed = 24;
  int valid = 0, exact = 0;
  for (int trial = 0; trial < 2000 && valid < 300; ++trial) {
    Config c = defaults();
    each_field(c, [&seed](const char*, auto& v) {
      using T = std::remove_cvref_t<decltype(v)>;
      if (kneectl::rng::uniform01(seed) > 0.3) return;  // about a third of the fields at a time
      if constexpr (std::is_same_v<T, float>) {
        if (std::isfinite(v) && v != 0.0f)
          v *= static_cast<float>(0.9 + 0.2 * kneectl::rng::uniform01(seed));
        else if (v == 0.0f)
          v = static_cast<float>(0.5 * kneectl::rng::uniform01(seed));
      } else {
        v = static_cast<T>(v + static_cast<T>(kneectl::rng::splitmix64(seed) % 3u));
      }
    });
    if (kneectl_validate_options(&c.p, &c.o, nullptr, nullptr) != KNEECTL_OK) continue;
    ++valid;
    const Bytes b = blob_of(c);
    Config back = defaults();
    std::memset(&back, 0x5A, sizeof back);
    if (!b.empty() && read(b, back) == KNEECTL_BLOB_OK && same_fields(back, c) && blob_of(back) == b) ++exact;
  }
  check(valid >= 300 && exact == valid, "random valid params and options: options -> block -> options exact in " +
                                            std::to_string(exact) + " of " + std::to_string(valid) + " draws");
}

// The firmware tests' refused variants.
bool make_bad(const std::string& kind, Bytes& b) {
  if (b.size() != KNEECTL_PARAMS_BLOB_SIZE) return false;
  if (kind == "payload_crc") {
    b[KNEECTL_PARAMS_BLOB_HEADER_SIZE + 8] ^= 0x01u;  // one bit of a field
  } else if (kind == "format_version") {
    put_u16(b, 4, KNEECTL_PARAMS_BLOB_FORMAT_VERSION + 1u);
    reseal(b);
  } else if (kind == "format_v1") {
    // A format 1 block as issue 14's writer made it: header, then a raw
    // kneectl_params of API v3 (184 B).
    b.resize(KNEECTL_PARAMS_BLOB_HEADER_SIZE + 184);
    put_u16(b, 4, 1u);
    put_u32(b, 8, 3u);
    put_u32(b, 12, 184u);
    reseal(b);
  } else if (kind == "api_version") {
    put_u32(b, 8, KNEECTL_API_VERSION + 1u);
    reseal(b);
  } else if (kind == "struct_size") {
    // A writer whose field list was 4 bytes shorter: consistent in itself
    // (its payload, its CRCs), wrong for this firmware.
    b.erase(b.end() - 4, b.end());
    put_u32(b, 12, KNEECTL_PARAMS_BLOB_PAYLOAD_SIZE - 4u);
    reseal(b);
  } else {
    return false;
  }
  return true;
}

int unit_checks() {
  const char* digits = "123456789";
  check(kneectl_crc32(0, digits, 9) == 0xCBF43926u, "CRC-32 of \"123456789\" is 0xCBF43926");
  check(kneectl_crc32(kneectl_crc32(0, digits, 4), digits + 4, 5) == 0xCBF43926u, "CRC-32 continued over two pieces");
  check(kneectl_crc32(0, digits, 0) == 0u, "CRC-32 of nothing is 0");

  const Config d = defaults();
  const Bytes b = blob_of(d);
  check(b.size() == KNEECTL_PARAMS_BLOB_SIZE && KNEECTL_PARAMS_BLOB_SIZE == 24u + 180u + 168u,
        "default params and options write a blob of header + 180 B of params + 168 B of options (" +
            std::to_string(b.size()) + " B)");
  check(b.size() > 5 && b[4] == 2 && b[5] == 0, "format_version 2");
  Config q;
  std::memset(&q, 0xA5, sizeof q);
  check(read(b, q) == KNEECTL_BLOB_OK && same_fields(d, q), "round trip: read gives the written params and options");
  check(blob_of(q) == b, "round trip: writing them again gives the same bytes");
  every_field_carried();
  random_round_trips();

  Bytes big = b;
  big.resize(4096, 0xFF);
  check(kneectl_params_blob_read(big.data(), big.size(), &q.p, &q.o) == KNEECTL_BLOB_OK,
        "a blob in a larger (erased) sector reads");

  // Every single-bit corruption is refused, and *params / *options stay untouched.
  int refused = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes c = b;
      c[i] ^= static_cast<unsigned char>(1u << bit);
      Config out, untouched;
      std::memset(&out, 0x5A, sizeof out);
      std::memset(&untouched, 0x5A, sizeof untouched);
      if (read(c, out) != KNEECTL_BLOB_OK && std::memcmp(&out, &untouched, sizeof out) == 0) ++refused;
    }
  }
  check(refused == static_cast<int>(b.size()) * 8,
        "every one of the " + std::to_string(b.size() * 8) + " single-bit corruptions is refused (" +
            std::to_string(refused) + ")");
  // A corrupted payload byte is refused by its CRC whatever the byte.
  int payload_crc = 0;
  for (std::size_t i = KNEECTL_PARAMS_BLOB_HEADER_SIZE; i < b.size(); ++i) {
    Bytes c = b;
    c[i] ^= 0xFFu;
    if (read(c, q) == KNEECTL_BLOB_ERROR_PAYLOAD_CRC) ++payload_crc;
  }
  check(payload_crc == static_cast<int>(KNEECTL_PARAMS_BLOB_PAYLOAD_SIZE),
        "every corrupted payload byte: payload_crc (" + std::to_string(payload_crc) + ")");

  const struct {
    const char* kind;
    kneectl_blob_error expected;
  } bad[] = {{"payload_crc", KNEECTL_BLOB_ERROR_PAYLOAD_CRC},
             {"format_version", KNEECTL_BLOB_ERROR_FORMAT_VERSION},
             {"format_v1", KNEECTL_BLOB_ERROR_FORMAT_V1},
             {"api_version", KNEECTL_BLOB_ERROR_API_VERSION},
             {"struct_size", KNEECTL_BLOB_ERROR_STRUCT_SIZE}};
  for (const auto& k : bad) {
    Bytes c = b;
    check(make_bad(k.kind, c) && read(c, q) == k.expected,
          std::string("refused with ") + kneectl_blob_error_name(k.expected) + ": " + k.kind);
  }
  check(std::string(kneectl_blob_error_name(KNEECTL_BLOB_ERROR_FORMAT_V1)) == "format_v1" &&
            std::string(kneectl_blob_error_name(KNEECTL_BLOB_ERROR_NO_ESTIMATOR)) == "no_estimator",
        "the new codes' names: format_v1, no_estimator");
  Bytes magic = b;
  magic[0] = 0xFF;
  check(read(magic, q) == KNEECTL_BLOB_ERROR_MAGIC, "erased flash / another magic: magic");
  Bytes header = b;
  header[13] ^= 0x10u;
  check(read(header, q) == KNEECTL_BLOB_ERROR_HEADER_CRC, "a corrupted header field: header_crc");
  int truncated = 0;
  for (std::size_t n = 0; n < b.size(); ++n)
    if (kneectl_params_blob_read(b.data(), n, &q.p, &q.o) == KNEECTL_BLOB_ERROR_TRUNCATED) ++truncated;
  check(truncated == static_cast<int>(b.size()), "every shorter length, header or payload cut: truncated (" +
                                                     std::to_string(truncated) + " of " + std::to_string(b.size()) + ")");

  // Intact but invalid: CRCs right, a field out of range (an option's too).
  Config invalid = d;
  invalid.p.safety.max_current_mA = 500.0f;
  check(blob_of(invalid).empty(), "the writer refuses invalid params");
  Config invalid_option = d;
  invalid_option.o.fatigue_source = 7u;
  check(blob_of(invalid_option).empty(), "the writer refuses invalid options");
  {
    // The same bytes as a valid blob but for one field, resealed: the reader's validation.
    Config v = d;
    v.o.model.mass_kg = 5.0f;
    Bytes iv = blob_of(v);
    const Bytes ref = blob_of(d);
    std::size_t diff = 0;
    for (std::size_t i = 0; i < iv.size(); ++i)
      if (iv[i] != ref[i] && i >= KNEECTL_PARAMS_BLOB_HEADER_SIZE) diff = i;
    const float bad_mass = -1.0f;
    const auto bits = std::bit_cast<std::uint32_t>(bad_mass);
    const std::size_t at = diff - (diff - KNEECTL_PARAMS_BLOB_HEADER_SIZE) % 4u;  // the float's first byte
    put_u32(iv, at, bits);
    reseal(iv);
    check(read(iv, q) == KNEECTL_BLOB_ERROR_INVALID_PARAMS, "intact blob of an invalid option (model.mass_kg < 0): invalid_params");
  }
  Bytes small(KNEECTL_PARAMS_BLOB_SIZE - 1);
  check(kneectl_params_blob_write(&d.p, &d.o, small.data(), small.size(), nullptr) == KNEECTL_BLOB_ERROR_CAPACITY,
        "the writer refuses a short buffer");
  check(kneectl_params_blob_read(nullptr, 10, &q.p, &q.o) == KNEECTL_BLOB_ERROR_NULL, "NULL blob");
  check(kneectl_params_blob_read(b.data(), b.size(), &q.p, nullptr) == KNEECTL_BLOB_ERROR_NULL, "NULL options");
  check(kneectl_params_blob_write(&d.p, nullptr, small.data(), small.size(), nullptr) == KNEECTL_BLOB_ERROR_NULL,
        "the writer: NULL options");
  Config estimator = d;
  estimator.o.fatigue_source = KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
  estimator.o.estimator.angle_noise_rad = 0.003f;
  Config est_back = defaults();
  check(read(blob_of(estimator), est_back) == KNEECTL_BLOB_OK && same_fields(est_back, estimator),
        "the estimator and its tuning travel (host build: estimator built in)");
  return failures == 0 ? 0 : 1;
}

std::vector<kneectl::Override> g_overrides;  // trailing key=value arguments, as knee_sim --set

int check_export(const char* blob_path, const char* config_path) {
  Bytes b;
  if (!read_file(blob_path, b)) {
    std::fprintf(stderr, "params_blob_test: cannot read %s\n", blob_path);
    return 2;
  }
  Config expected = defaults();
  const kneectl::Scenario scenario = kneectl::load_scenario(config_path, g_overrides);
  if (const auto why = kneectl::to_c_params(scenario, expected.p, expected.o)) {
    std::fprintf(stderr, "params_blob_test: %s\n", why->c_str());
    return 2;
  }
  Config got = defaults();
  const kneectl_blob_error e = read(b, got);
  check(e == KNEECTL_BLOB_OK, std::string(blob_path) + " reads: " + kneectl_blob_error_name(e));
  check(b.size() == KNEECTL_PARAMS_BLOB_SIZE, "file size is header + payload");
  std::string diff;
  check(same_fields(got, expected, &diff), "its params and options are the config's, every field" +
                                               (diff.empty() ? std::string() : " (differs: " + diff + ")"));
  check(blob_of(got) == b, "writing them again gives the file's bytes");
  const Config d = defaults();
  std::printf("info  %s: params and options %s the C API's defaults bit for bit\n", config_path,
              same_fields(d, got) ? "equal" : "differ from");
  return failures == 0 ? 0 : 1;
}

// The bench record for CONFIG: its plant, initial state, substeps and length.
bool bench_of(const kneectl::Scenario& s, kneectl_fw::BenchPatient& out, std::string& why) {
  const auto& loop = s.loop;
  const auto f = [](double v) { return static_cast<float>(v); };
  const auto& ps = loop.patient_stimulator;
  const auto& cs = loop.controller.stimulator;
  if (f(ps.threshold_current_mA) != f(cs.threshold_current_mA) || f(ps.saturation_current_mA) != f(cs.saturation_current_mA)) {
    why = "the bench passes u to the patient: plant.stimulator must equal the controller's";
    return false;
  }
  std::memset(&out, 0, sizeof out);
  out.magic = kneectl_fw::bench_patient_magic;
  out.duration_ticks = static_cast<std::uint32_t>(loop.duration_ticks);
  for (int i = 0; i < 4; ++i) out.initial_state[i] = f(loop.initial_state[i]);
  kneectl::ControllerConfig<double> k{};
  k.model = loop.plant;
  k.observer = loop.plant.muscle.dynamics;
  k.observer_substeps = loop.substeps;
  kneectl_default_params(&out.params);
  kneectl_default_options(&out.options);
  kneectl::c_fields::to_c(k, out.params);
  kneectl::c_fields::to_c(k, out.options);
  out.crc32 = kneectl_fw::bench_crc32(out);
  if (!kneectl_fw::bench_record_valid(out)) {
    why = "the bench cannot run this scenario (substeps or duration out of the record's range)";
    return false;
  }
  return true;
}

int write_bench(const char* config_path, const char* out_path) {
  const kneectl::Scenario s = kneectl::load_scenario(config_path, g_overrides);
  kneectl_fw::BenchPatient bench;
  std::string why;
  if (!bench_of(s, bench, why)) {
    std::fprintf(stderr, "params_blob_test: %s: %s\n", config_path, why.c_str());
    return 2;
  }
  // The record's bytes; QEMU's loader puts them at the sector + bench_patient_offset.
  Bytes record(sizeof bench);
  std::memcpy(record.data(), &bench, sizeof bench);
  return write_file(out_path, record) ? 0 : 2;
}

struct Sample {
  std::uint32_t tick, mode;
  float theta_rad, mu;
};

// The host float run: the block's controller through the C API on the
// bench's plant, as hal_mps2_sim.cpp and rt_tick.cpp run it.
bool host_run(const kneectl::Scenario& s, std::vector<Sample>& out, std::uint32_t& first_fault, std::string& why) {
  first_fault = KNEECTL_FAULT_NONE;
  Config c = defaults();
  if (const auto e = kneectl::to_c_params(s, c.p, c.o)) {
    why = *e;
    return false;
  }
  // Through the block's bytes, as the firmware gets them.
  const Bytes blob = blob_of(c);
  Config back = defaults();
  if (blob.empty() || read(blob, back) != KNEECTL_BLOB_OK) {
    why = "block does not round-trip";
    return false;
  }
  kneectl_fw::BenchPatient bench;
  if (!bench_of(s, bench, why)) return false;
  static kneectl_controller ctrl;
  std::memset(&ctrl, 0, sizeof ctrl);
  if (kneectl_init_with_options(&ctrl, &back.p, &back.o) != KNEECTL_OK) {
    why = "kneectl_init_with_options refused";
    return false;
  }
  const kneectl::KneePlant<float> plant(kneectl_fw::bench_plant(bench));
  const kneectl::Rk4Stepper<float> stepper{bench.params.observer.substeps};
  const float dt_s = 1.0f / back.p.rate_hz;
  kneectl::PlantState<float> x = kneectl_fw::bench_initial_state(bench);
  std::uint32_t last_mode = 0;
  for (std::uint32_t k = 0; k <= bench.duration_ticks; ++k) {
    kneectl_sample sample{};
    sample.theta_rad = x[kneectl::state_index::theta];
    sample.sequence = k;
    sample.has_sequence = 1;
    kneectl_command cmd;
    if (kneectl_tick_sample(&ctrl, &sample, &cmd) != KNEECTL_OK) {
      why = "tick failed";
      return false;
    }
    if (first_fault == KNEECTL_FAULT_NONE) first_fault = cmd.fault;
    if (k % 10u == 0u || cmd.mode != last_mode) out.push_back({k, cmd.mode, sample.theta_rad, cmd.fatigue_estimate});
    last_mode = cmd.mode;
    stepper.advance(plant, x, kneectl::PlantInput<float>{cmd.motor_torque_Nm, cmd.u_fes}, dt_s);
  }
  return true;
}

// The accuracy figures for QEMU float against host float μ̂ and host
// float against host double, and
// issue 6's angle tolerance (0.05°) for θ; the same modes at every sample.
constexpr double mu_tolerance = 1e-5;
constexpr double float_double_mu_tolerance = 1e-4;  // the host float against host double
constexpr double theta_tolerance_rad = 0.05 * 3.14159265358979323846 / 180.0;

int compare_run(const char* config_path, const char* fw_output) {
  const kneectl::Scenario s = kneectl::load_scenario(config_path, g_overrides);
  std::vector<Sample> host;
  std::string why;
  std::uint32_t host_fault = KNEECTL_FAULT_NONE;
  if (!host_run(s, host, host_fault, why)) {
    std::fprintf(stderr, "params_blob_test: %s: %s\n", config_path, why.c_str());
    return 2;
  }
  std::ifstream in(fw_output);
  if (!in) {
    std::fprintf(stderr, "params_blob_test: cannot read %s\n", fw_output);
    return 2;
  }
  std::vector<Sample> fw;
  std::string line;
  bool record_patient = false;
  while (std::getline(in, line)) {
    if (line == "bench patient: the record's") record_patient = true;
    if (line.rfind("bench_sample ", 0) != 0) continue;
    std::istringstream ls(line.substr(13));
    std::string th, mu;
    Sample x{};
    ls >> x.tick >> x.mode >> th >> mu;
    x.theta_rad = std::bit_cast<float>(static_cast<std::uint32_t>(std::stoul(th, nullptr, 16)));
    x.mu = std::bit_cast<float>(static_cast<std::uint32_t>(std::stoul(mu, nullptr, 16)));
    fw.push_back(x);
  }
  check(record_patient, "the firmware ran the bench record's patient");
  // A run that faulted (0 N·m, 0 mA) would match trivially: the bench must be healthy.
  check(host_fault == KNEECTL_FAULT_NONE, "the host float run drives the knee with no fault (fault " +
                                              std::to_string(host_fault) + ")");
  check(fw.size() == host.size(), "as many samples (every 10th tick and every switch) as the host run: " +
                                      std::to_string(fw.size()) + " and " + std::to_string(host.size()));
  double max_mu = 0, max_theta = 0;
  std::size_t same_ticks_modes = 0, switches = 0;
  for (std::size_t i = 0; i < fw.size() && i < host.size(); ++i) {
    if (fw[i].tick == host[i].tick && fw[i].mode == host[i].mode) ++same_ticks_modes;
    if (i > 0 && host[i].mode != host[i - 1].mode) ++switches;
    max_mu = std::max(max_mu, std::fabs(static_cast<double>(fw[i].mu) - host[i].mu));
    max_theta = std::max(max_theta, std::fabs(static_cast<double>(fw[i].theta_rad) - host[i].theta_rad));
  }
  check(same_ticks_modes == host.size() && switches > 0,
        "the same mode at every sample, every switch at the same tick (" + std::to_string(switches) + " switches)");
  // The host double run of the scenario (the reference estimator, the same
  // plant): host float against it within the 1e-4, at the samples'
  // ticks.
  std::vector<double> double_mu;
  {
    kneectl::ClosedLoop<double> loop(s.loop);
    const auto r = loop.run([&](const kneectl::TickRecord<double>& rec) {
      double_mu.push_back(rec.command.fatigue_estimate);
    });
    check(r.status == kneectl::RunStatus::completed, "the host double run completes");
  }
  double max_mu_double = 0;
  for (const Sample& h : host) {
    if (h.tick < double_mu.size())
      max_mu_double = std::max(max_mu_double, std::fabs(static_cast<double>(h.mu) - double_mu[h.tick]));
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "max |mu_hat QEMU - host float| = %.3g <= %.0e", max_mu, mu_tolerance);
  check(max_mu <= mu_tolerance, buf);
  std::snprintf(buf, sizeof buf, "max |mu_hat host float - host double| = %.3g <= %.0e", max_mu_double,
                float_double_mu_tolerance);
  check(!double_mu.empty() && max_mu_double <= float_double_mu_tolerance, buf);
  std::snprintf(buf, sizeof buf, "max |theta QEMU - host float| = %.3g rad <= %.3g (0.05 deg)", max_theta,
                theta_tolerance_rad);
  check(max_theta <= theta_tolerance_rad, buf);
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 1) return unit_checks();
    const std::string mode = argv[1];
    for (int i = 4; i < argc && mode != "--make-bad"; ++i) {
      const auto o = kneectl::parse_override(argv[i]);
      if (!o) {
        std::fprintf(stderr, "params_blob_test: not key=value: %s\n", argv[i]);
        return 2;
      }
      g_overrides.push_back(*o);
    }
    if (mode == "--check-export" && argc >= 4) return check_export(argv[2], argv[3]);
    if (mode == "--write-bench" && argc >= 4) return write_bench(argv[2], argv[3]);
    if (mode == "--compare-run" && argc >= 4) return compare_run(argv[2], argv[3]);
    // A record with one byte of its plant flipped: its CRC no longer holds.
    if (mode == "--corrupt-bench" && argc == 4) {
      Bytes b;
      if (!read_file(argv[2], b) || b.size() < 64) return 2;
      b[40] = static_cast<unsigned char>(b[40] ^ 0x10u);
      return write_file(argv[3], b) ? 0 : 2;
    }
    if (mode == "--make-bad" && argc == 5) {
      Bytes b;
      if (!read_file(argv[3], b) || !make_bad(argv[2], b) || !write_file(argv[4], b)) {
        std::fprintf(stderr, "params_blob_test: --make-bad %s %s %s failed\n", argv[2], argv[3], argv[4]);
        return 2;
      }
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "params_blob_test: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr,
               "usage: %s [--check-export BLOB CONFIG | --make-bad KIND IN OUT | --write-bench CONFIG OUT | "
               "--compare-run CONFIG FW_OUTPUT | --corrupt-bench IN OUT]\n",
               argv[0]);
  return 2;
}
