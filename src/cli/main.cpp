// slstudio-cli entry point: dispatches to the registered commands.
#include <algorithm>
#include <iostream>

#include "cli/command.h"
#include "core/error.h"
#include "core/util/memory.h"

namespace sl::cli {

namespace {
std::map<std::string, Command>& registry() {
    static std::map<std::string, Command> r;
    return r;
}

void printOverview() {
    std::cout << "usage: slstudio-cli <command> [options]\n\n"
                 "SLStudio command-line tool: structured-light patterns, reconstruction,\n"
                 "simulation and calibration without the GUI.\n\ncommands:\n";
    size_t width = 12;
    for (const auto& entry : registry()) width = std::max(width, entry.first.size());
    for (const auto& [name, c] : registry()) {
        std::cout << "  " << name;
        for (size_t i = name.size(); i < width + 2; ++i) std::cout << ' ';
        std::cout << c.summary << "\n";
    }
    std::cout << "\nRun 'slstudio-cli <command> --help' for a command's options.\n";
}
}  // namespace

bool registerCommand(Command c) {
    registry()[c.name] = std::move(c);
    return true;
}

const std::map<std::string, Command>& commands() { return registry(); }

Args::Args(const std::vector<std::string>& argv, const std::vector<std::string>& flagNames) {
    auto isFlag = [&](const std::string& n) {
        for (const auto& f : flagNames)
            if (f == n) return true;
        return n == "help";
    };
    for (size_t i = 0; i < argv.size(); ++i) {
        const std::string& a = argv[i];
        if (a.rfind("--", 0) == 0 && a.size() > 2) {
            std::string name = a.substr(2);
            const auto eq = name.find('=');
            if (eq != std::string::npos) {
                values_[name.substr(0, eq)].push_back(name.substr(eq + 1));
                continue;
            }
            if (isFlag(name)) {
                values_[name].push_back("1");
                continue;
            }
            // Take every following non-option token (multi-valued options such as --frames).
            auto& v = values_[name];
            size_t j = i + 1;
            while (j < argv.size() && !(argv[j].rfind("--", 0) == 0 && argv[j].size() > 2))
                v.push_back(argv[j++]);
            if (v.empty()) throw UsageError{"option --" + name + " needs a value"};
            i = j - 1;
        } else {
            positional_.push_back(a);
        }
    }
}

bool Args::has(const std::string& name) const { return values_.count(name) != 0; }

std::string Args::get(const std::string& name) const {
    auto it = values_.find(name);
    if (it == values_.end()) throw UsageError{"missing required option --" + name};
    if (it->second.size() != 1) throw UsageError{"option --" + name + " takes one value"};
    return it->second.front();
}

std::string Args::get(const std::string& name, const std::string& fallback) const {
    return has(name) ? get(name) : fallback;
}

std::vector<std::string> Args::getAll(const std::string& name) const {
    auto it = values_.find(name);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
}

int Args::getInt(const std::string& name, int fallback) const {
    if (!has(name)) return fallback;
    const std::string v = get(name);
    try {
        size_t pos = 0;
        const int x = std::stoi(v, &pos);
        if (pos != v.size()) throw std::invalid_argument(v);
        return x;
    } catch (const std::exception&) {
        throw UsageError{"option --" + name + " expects an integer, got '" + v + "'"};
    }
}

CodecDir Args::getDir() const {
    try {
        return parseCodecDir(get("dir", "h"));
    } catch (const CodecError& e) {
        throw UsageError{e.what()};
    }
}

double Args::getDouble(const std::string& name, double fallback) const {
    if (!has(name)) return fallback;
    const std::string v = get(name);
    try {
        size_t pos = 0;
        const double x = std::stod(v, &pos);
        if (pos != v.size()) throw std::invalid_argument(v);
        return x;
    } catch (const std::exception&) {
        throw UsageError{"option --" + name + " expects a number, got '" + v + "'"};
    }
}

void Args::allowOnly(const std::vector<std::string>& known) const {
    for (const auto& [name, v] : values_) {
        bool ok = name == "help";
        for (const auto& k : known) ok = ok || k == name;
        if (!ok) throw UsageError{"unknown option --" + name};
    }
}

std::pair<int, int> parseSize(const std::string& text, const std::string& option) {
    const auto x = text.find_first_of("xX");
    try {
        if (x == std::string::npos) throw std::invalid_argument(text);
        size_t p1 = 0, p2 = 0;
        const int w = std::stoi(text.substr(0, x), &p1);
        const int h = std::stoi(text.substr(x + 1), &p2);
        if (p1 != x || p2 != text.size() - x - 1 || w <= 0 || h <= 0)
            throw std::invalid_argument(text);
        return {w, h};
    } catch (const std::exception&) {
        throw UsageError{"option --" + option + " expects WIDTHxHEIGHT, got '" + text + "'"};
    }
}

}  // namespace sl::cli

int main(int argc, char** argv) {
    using namespace sl::cli;
    sl::keepFreedImageMemory();
    std::vector<std::string> args(argv + 1, argv + argc);
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
        printOverview();
        return args.empty() ? kUsage : kOk;
    }
    auto it = commands().find(args[0]);
    if (it == commands().end()) {
        std::cerr << "slstudio-cli: unknown command '" << args[0] << "'\n\n";
        printOverview();
        return kUsage;
    }
    const Command& cmd = it->second;
    std::vector<std::string> rest(args.begin() + 1, args.end());
    try {
        Args parsed(rest, cmd.flags);
        if (parsed.has("help") || std::find(rest.begin(), rest.end(), "-h") != rest.end()) {
            std::cout << cmd.usage;
            return kOk;
        }
        return cmd.run(parsed);
    } catch (const UsageError& e) {
        std::cerr << "slstudio-cli " << cmd.name << ": " << e.message << "\n\n" << cmd.usage;
        return kUsage;
    } catch (const sl::CloudIoError& e) {
        std::cerr << "slstudio-cli " << cmd.name << ": " << e.what() << "\n";
        return kOutputFailed;
    } catch (const sl::Error& e) {
        std::cerr << "slstudio-cli " << cmd.name << ": " << e.what() << "\n";
        return kBadInput;
    } catch (const std::exception& e) {
        std::cerr << "slstudio-cli " << cmd.name << ": error: " << e.what() << "\n";
        return kFailure;
    }
}
