// quadtune schema: the JSON Schema of a file format, generated from the format table its loader
// reads with (core/json_format.hpp), and a check of one file by that loader (docs/formats.md).
#include <iostream>

#include "cli/commands.hpp"
#include "quadtune/core/json_format.hpp"
#include "quadtune/io/airframe_file.hpp"
#include "quadtune/io/disturbance_set.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/problem_file.hpp"
#include "quadtune/io/requirements_file.hpp"
#include "quadtune/runtime/gain_set_file.hpp"

namespace quadtune::cli {

namespace {

struct FileFormat {
  const char* name;
  const char* title;
  const ObjectFormat& (*format)();
  void (*load)(const std::string& path);
};

const FileFormat kFormats[] = {
    {"airframe", "quadtune airframe, format version 1", &airframe_format,
     [](const std::string& path) { load_airframe(path); }},
    {"gainset", "quadtune gain set, format version 1", &gain_set_format,
     [](const std::string& path) { load_gain_set(path); }},
    {"problem", "quadtune problem, format version 1", &problem_format,
     [](const std::string& path) { load_problem(path); }},
    {"disturbance_set", "quadtune disturbance set, format version 1", &disturbance_set_format,
     [](const std::string& path) { load_disturbance_set(path); }},
    // The metrics of both modes are accepted here; the problem a file is used with decides.
    {"requirements", "quadtune requirements, format version 1", &requirements_file_format,
     [](const std::string& path) { load_requirements_file(path, FlightMode::position); }},
};

const FileFormat& file_format(const std::string& name) {
  for (const FileFormat& f : kFormats)
    if (name == f.name) return f;
  throw InputError("--format: \"" + name + "\" is not a file format: one of airframe, gainset, problem, disturbance_set, requirements");
}

}  // namespace

void add_schema_command(CLI::App& app, Action& run) {
  struct Options {
    std::string format, out, check;
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("schema", "Print the JSON Schema of a file format (or check a file against its loader)");
  cmd->add_option("--format", o->format, "airframe, gainset, problem, disturbance_set or requirements")->required();
  cmd->add_option("--out", o->out, "Write the schema to this file instead of standard output")->check(non_empty_path());
  cmd->add_flag("--force", o->force, "Overwrite an existing --out file");
  cmd->add_option("--check", o->check, "Load this file with the format's loader instead: exit 0 if it is accepted, 2 if not");
  cmd->callback([&run, o] {
    run = [o] {
      const FileFormat& f = file_format(o->format);
      if (!o->check.empty()) {
        if (!o->out.empty()) throw InputError("--check and --out: give one of them");
        f.load(o->check);
        std::cout << o->check << ": accepted as a " << o->format << " file by its loader (every rule of "
                  << "docs/formats.md, the rules between values too)\n";
        return 0;
      }
      if (!o->out.empty()) check_output_file(o->out, o->force, "--out");
      const std::string text = json_schema_text(f.format(), f.title);
      if (o->out.empty()) std::cout << text;
      else write_output_file(o->out, text);
      return 0;
    };
  });
}

}  // namespace quadtune::cli
