/// @file describe.cpp
/// The build-time generator: a small host program linked with one FMU's variable table
/// (its fmu_definition()) that writes
///   <dir>/modelDescription.xml        FMI 2.0 model description
///   <dir>/documentation/index.html    what the FMU is (the model folder's description.html)
///                                     and its variables table
/// with --markdown FILE, the variables table as Markdown (spliced into docs/fmu.md), and
/// with --reference FILE, a reference result: the DefaultExperiment with the default
/// values, run through the FMU's Model (co-simulation, inputs at their start values),
/// outputs every 10 steps (1 s), CSV with a "time" column, as importers cross-check.
///
/// Usage: describe OUTDIR --description description.html [--markdown FILE]
///                        [--reference FILE] [--runtime-dependency LIB]...
/// The GUID is the table's hash (ModelInfo::guid), the same function the binary uses in
/// fmi2Instantiate, so the XML and the binary cannot disagree.
#include "model.hpp"

#include <auvtrack/version.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace auvtrack::fmi2;
namespace fs = std::filesystem;

namespace {

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

/// 1-based ModelVariables indices of `names`, ascending, space-separated.
std::string indices(const ModelInfo& info, const std::vector<std::string>& names) {
  std::set<unsigned> idx;
  for (const auto& n : names) idx.insert(info.vr(n) + 1);
  std::string out;
  for (unsigned i : idx) out += (out.empty() ? "" : " ") + std::to_string(i);
  return out;
}

std::string unknown(const ModelInfo& info, unsigned vr, bool with_dependencies) {
  const Variable& v = info.at(vr);
  std::string s = "    <Unknown index=\"" + std::to_string(vr + 1) + "\"";
  if (with_dependencies && v.dependencies_known)
    s += " dependencies=\"" + indices(info, v.dependencies) + "\"";
  return s + "/>\n";
}

std::string start_text(const Variable& v) {
  if (v.string_start) return *v.string_start;
  if (!v.start) return "";
  switch (v.type) {
    case Type::Integer:
      return std::to_string(static_cast<long long>(*v.start));
    case Type::Boolean:
      return *v.start != 0.0 ? "true" : "false";
    case Type::Real:
    case Type::String:
      break;
  }
  return format_real(*v.start);
}

std::string model_description(const ModelInfo& info) {
  std::ostringstream o;
  const auto& ex = info.default_experiment;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Generated at build time from the variable table in fmu/" << info.model_name
    << "/ by fmu/fmi2/describe.cpp. Do not edit. -->\n"
    << "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"" << info.model_name << "\" guid=\""
    << info.guid() << "\" description=\"" << xml_escape(info.description)
    << "\" author=\"auvtrack\" version=\"" << info.version << "\" generationTool=\"auvtrack "
    << auvtrack::version
    << " (fmu/fmi2/describe)\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n";
  const char* common =
      " canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\""
      " canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\""
      " providesDirectionalDerivative=\"false\"";
  if (info.model_exchange)
    o << "  <ModelExchange modelIdentifier=\"" << info.model_name
      << "\" needsExecutionTool=\"false\" completedIntegratorStepNotNeeded=\"true\"" << common
      << "/>\n";
  if (info.co_simulation)
    o << "  <CoSimulation modelIdentifier=\"" << info.model_name
      << "\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\""
         " canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\""
         " canRunAsynchronuously=\"false\""
      << common << "/>\n";

  std::set<std::string> used;
  for (const auto& v : info.variables())
    if (!v.unit.empty()) used.insert(v.unit);
  o << "  <UnitDefinitions>\n";
  for (const auto& u : ModelInfo::units()) {
    if (!used.count(u.name)) continue;
    if (!u.has_base_unit) {
      o << "    <Unit name=\"" << xml_escape(u.name) << "\"/>\n";
      continue;
    }
    o << "    <Unit name=\"" << xml_escape(u.name) << "\">\n      <BaseUnit";
    if (u.kg) o << " kg=\"" << u.kg << "\"";
    if (u.m) o << " m=\"" << u.m << "\"";
    if (u.s) o << " s=\"" << u.s << "\"";
    if (u.rad) o << " rad=\"" << u.rad << "\"";
    o << "/>\n    </Unit>\n";
  }
  o << "  </UnitDefinitions>\n";

  o << "  <LogCategories>\n";
  for (const auto& c : ModelInfo::log_categories())
    o << "    <Category name=\"" << c.name << "\" description=\"" << xml_escape(c.description)
      << "\"/>\n";
  o << "  </LogCategories>\n";

  o << "  <DefaultExperiment startTime=\"" << format_real(ex.start_time) << "\" stopTime=\""
    << format_real(ex.stop_time) << "\" tolerance=\"" << format_real(ex.tolerance)
    << "\" stepSize=\"" << format_real(ex.step_size) << "\"/>\n";

  o << "  <ModelVariables>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    o << "    <!-- index " << vr + 1 << " -->\n"
      << "    <ScalarVariable name=\"" << xml_escape(v.name) << "\" valueReference=\"" << vr
      << "\" description=\"" << xml_escape(v.description) << "\" causality=\""
      << to_string(v.causality) << "\" variability=\"" << to_string(v.variability) << "\"";
    if (v.initial != Initial::None) o << " initial=\"" << to_string(v.initial) << "\"";
    o << ">\n      <" << to_string(v.type);
    if (!v.unit.empty()) o << " unit=\"" << xml_escape(v.unit) << "\"";
    if (v.nominal) o << " nominal=\"" << format_real(*v.nominal) << "\"";
    if (v.start || v.string_start) o << " start=\"" << xml_escape(start_text(v)) << "\"";
    if (!v.derivative_of.empty()) o << " derivative=\"" << info.vr(v.derivative_of) + 1 << "\"";
    o << "/>\n    </ScalarVariable>\n";
  }
  o << "  </ModelVariables>\n";

  o << "  <ModelStructure>\n";
  o << "   <Outputs>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr)
    if (info.at(vr).causality == Causality::Output) o << unknown(info, vr, true);
  o << "   </Outputs>\n";
  const auto derivatives = info.derivatives();
  if (!derivatives.empty()) {
    o << "   <Derivatives>\n";
    for (unsigned vr : derivatives) o << unknown(info, vr, true);
    o << "   </Derivatives>\n";
  }
  // Initial unknowns: outputs with initial approx/calculated, states and derivatives
  // (calculated). Their dependencies in initialization mode are all parameters and
  // inputs, so the attribute is omitted (= depends on all knowns).
  std::set<unsigned> initial;
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    if (v.causality == Causality::Output &&
        (v.initial == Initial::Approx || v.initial == Initial::Calculated))
      initial.insert(vr);
  }
  for (unsigned d : derivatives) {
    for (unsigned vr : {d, info.vr(info.at(d).derivative_of)}) {
      const Variable& v = info.at(vr);
      if (v.initial == Initial::Approx || v.initial == Initial::Calculated) initial.insert(vr);
    }
  }
  if (!initial.empty()) {
    o << "   <InitialUnknowns>\n";
    for (unsigned vr : initial) o << unknown(info, vr, false);
    o << "   </InitialUnknowns>\n";
  }
  o << "  </ModelStructure>\n</fmiModelDescription>\n";
  return o.str();
}

std::string unit_or_dash(const Variable& v) { return v.unit.empty() ? "-" : v.unit; }
std::string start_or_dash(const Variable& v) {
  return v.start || v.string_start ? start_text(v) : "-";
}

std::string variables_html(const ModelInfo& info) {
  std::ostringstream o;
  o << "<table>\n<tr><th>Name</th><th>Value reference</th><th>Causality</th>"
       "<th>Variability</th><th>Type</th><th>Start</th><th>Unit</th><th>Description</th></tr>\n";
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    o << "<tr><td><code>" << xml_escape(v.name) << "</code></td><td>" << vr << "</td><td>"
      << to_string(v.causality) << "</td><td>" << to_string(v.variability) << "</td><td>"
      << to_string(v.type) << "</td><td>" << xml_escape(start_or_dash(v)) << "</td><td>"
      << xml_escape(unit_or_dash(v)) << "</td><td>" << xml_escape(v.description) << "</td></tr>\n";
  }
  o << "</table>\n";
  return o.str();
}

std::string variables_markdown(const ModelInfo& info) {
  std::ostringstream o;
  o << "| Name | VR | Causality | Variability | Type | Start | Unit | Description |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (unsigned vr = 0; vr < info.size(); ++vr) {
    const Variable& v = info.at(vr);
    o << "| `" << v.name << "` | " << vr << " | " << to_string(v.causality) << " | "
      << to_string(v.variability) << " | " << to_string(v.type) << " | "
      << md_escape(start_or_dash(v)) << " | " << md_escape(unit_or_dash(v)) << " | "
      << md_escape(v.description) << " |\n";
  }
  return o.str();
}

std::string replace_all(std::string s, const std::string& key, const std::string& value) {
  for (std::size_t p = s.find(key); p != std::string::npos; p = s.find(key, p + value.size()))
    s.replace(p, key.size(), value);
  return s;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

std::string documentation(const ModelInfo& info, const std::string& description,
                          const std::vector<std::string>& runtime_dependencies) {
  const auto& ex = info.default_experiment;
  std::string interfaces;
  if (info.co_simulation) interfaces += "co-simulation";
  if (info.model_exchange)
    interfaces += std::string(interfaces.empty() ? "" : " and ") + "model exchange";
  std::string deps;
  if (runtime_dependencies.empty()) {
    deps =
        "<p>None beyond the C library: <code>libc</code> and <code>libm</code> (SUNDIALS, "
        "libstdc++ and libgcc are linked statically). Only the <code>fmi2*</code> "
        "functions are exported.</p>\n";
  } else {
    deps =
        "<p>This binary was built against an MPI-enabled SUNDIALS (linked statically), "
        "whose core references MPI: besides <code>libc</code> and <code>libm</code> it "
        "needs at run time:</p>\n<ul>\n";
    for (const auto& d : runtime_dependencies)
      deps += "<li><code>" + xml_escape(d) + "</code></li>\n";
    deps +=
        "</ul>\n<p>Install the MPI runtime (Debian: <code>libopenmpi3t64</code> or the "
        "package providing these libraries) on machines that load the FMU.</p>\n";
  }
  std::string body = description;
  body = replace_all(body, "@MODEL_NAME@", info.model_name);
  body = replace_all(body, "@VERSION@", info.version);
  body = replace_all(body, "@GUID@", info.guid());
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << info.model_name << " (auvtrack " << info.version << ")</title>\n"
    << "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}"
       "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;"
       "text-align:left;vertical-align:top}code{font-size:95%}</style>\n</head>\n<body>\n"
    << "<!-- Generated at build time by fmu/fmi2/describe.cpp from fmu/" << info.model_name
    << "/description.html and the variable table. -->\n"
    << "<h1>" << info.model_name << "</h1>\n<p><em>" << xml_escape(info.description)
    << "</em></p>\n<p>FMI 2.0 " << interfaces << " FMU, auvtrack " << info.version
    << ", GUID <code>" << info.guid() << "</code>. Default experiment "
    << format_real(ex.start_time) << "&ndash;" << format_real(ex.stop_time) << " s, step "
    << format_real(ex.step_size) << " s, tolerance " << format_real(ex.tolerance) << ".</p>\n"
    << body << "\n<h2>Variables</h2>\n"
    << "<p>Value references are the table positions. Parameters are checked when "
       "initialization ends (<code>fmi2ExitInitializationMode</code>): a bad value gives "
       "<code>fmi2Error</code> with a message naming the parameter and the constraint.</p>\n"
    << variables_html(info) << "<h2>Runtime dependencies</h2>\n"
    << deps
    << "<h2>Logging</h2>\n<p>Log categories (<code>fmi2SetDebugLogging</code>):</p>\n<ul>\n";
  for (const auto& c : ModelInfo::log_categories())
    o << "<li><code>" << c.name << "</code>: " << xml_escape(c.description) << "</li>\n";
  o << "</ul>\n</body>\n</html>\n";
  return o.str();
}

/// The default experiment through the Model adapter (the binary runs the same code).
std::string reference_csv(const Definition& def) {
  const ModelInfo& info = def.info;
  const auto& ex = info.default_experiment;
  Values values(info);
  Experiment experiment;
  experiment.start_time = ex.start_time;
  experiment.tolerance_defined = true;  // as a master passing the DefaultExperiment's
  experiment.tolerance = ex.tolerance;
  experiment.stop_time_defined = true;  // fmpy passes the stop time too
  experiment.stop_time = ex.stop_time;
  auto model = def.create(values, experiment, Interface::CoSimulation);
  std::vector<unsigned> outs;
  for (unsigned vr = 0; vr < info.size(); ++vr)
    if (info.at(vr).causality == Causality::Output) outs.push_back(vr);
  std::ostringstream o;
  o << "\"time\"";
  for (unsigned vr : outs) o << ",\"" << info.at(vr).name << "\"";
  o << "\n";
  const double interval = 10 * ex.step_size;
  const auto n = static_cast<long>(std::llround((ex.stop_time - ex.start_time) / interval));
  for (long k = 0; k <= n; ++k) {
    const double t = ex.start_time + static_cast<double>(k) * interval;
    if (k > 0) model->do_step(values, t);
    model->update(values);
    o << format_real(t);
    for (unsigned vr : outs) o << ',' << format_real(values[vr]);
    o << "\n";
  }
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2) {
      std::cerr << "usage: " << argv[0]
                << " OUTDIR --description FILE [--markdown FILE] [--reference FILE]"
                   " [--runtime-dependency LIB]...\n";
      return 2;
    }
    const fs::path out = argv[1];
    fs::path description_file, markdown, reference;
    std::vector<std::string> runtime_dependencies;
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
      if (a == "--description") {
        description_file = argv[++i];
      } else if (a == "--markdown") {
        markdown = argv[++i];
      } else if (a == "--reference") {
        reference = argv[++i];
      } else if (a == "--runtime-dependency") {
        const std::string d = argv[++i];
        if (!d.empty()) runtime_dependencies.push_back(d);
      } else {
        throw std::runtime_error("unknown argument " + a);
      }
    }
    if (description_file.empty()) throw std::runtime_error("--description is required");
    const ModelInfo& info = fmu_definition().info;
    info.check();
    write_file(out / "modelDescription.xml", model_description(info));
    write_file(out / "documentation" / "index.html",
               documentation(info, read_file(description_file), runtime_dependencies));
    if (!markdown.empty()) write_file(markdown, variables_markdown(info));
    if (!reference.empty()) write_file(reference, reference_csv(fmu_definition()));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    return 1;
  }
}
