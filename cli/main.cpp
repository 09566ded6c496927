// umbra: the command-line client. Subcommands live in their own files.
#include <CLI/CLI.hpp>

#include "cli/diff_command.h"
#include "cli/farm_commands.h"
#include "cli/info_command.h"
#include "cli/render_command.h"

int main(int argc, char** argv) {
    CLI::App app{"umbra: renders images and their shadow layers into multi-part OpenEXR"};
    app.require_subcommand(1);
    umbra::cli::add_render_command(app);
    umbra::cli::add_info_command(app);
    umbra::cli::add_diff_command(app);
    umbra::cli::add_farm_commands(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::RuntimeError& e) {
        return e.get_exit_code();
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    return 0;
}
