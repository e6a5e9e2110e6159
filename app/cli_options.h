#pragma once
// Option parsing shared by the batch commands: numbers with their option named in the error, the
// output-path check made before any work, and errors folded to the CLI's single stderr line.
#include <functional>
#include <string>

namespace cw::app {

// An integer in [min_value, 1e9]; throws cw::Error("OPTION: expects an integer >= MIN, got 'TEXT'").
int parse_int(const std::string& option, const std::string& text, int min_value);

// A finite number; throws cw::Error("OPTION: expects a number, got 'TEXT'").
double parse_double(const std::string& option, const std::string& text);

// Throws cw::Error naming `path` when its extension is not a mesh format, its folder does not exist
// or it is a folder.
void check_output_path(const std::string& path);

// The message with line breaks replaced by spaces (errors are one line on stderr).
std::string one_line(std::string message);

// Runs a command's body: its exit code, or 1 after printing a cw::Error (or running out of memory)
// as one "cagewarp: ..." line on stderr.
int run_reporting_errors(const std::function<int()>& body);

}  // namespace cw::app
