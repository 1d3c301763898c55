using System.CommandLine;
using System.CommandLine.Parsing;
using System.Globalization;
using System.Runtime.InteropServices;
using Clumsy.Sim.Missions;

namespace Clumsy.Sim.Cli;

/// <summary>
/// The mission runner's command line (System.CommandLine): <c>[--mission FILE] [--virtual-time]
/// [--seed N] [--out DIR]</c>, <c>--help</c>. Exit codes: 0 every row Done, 1 a row not Done, 2 a bad
/// mission file or bad arguments (the message on the error writer), 128 + the signal when a signal
/// stopped the run: 130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM).
/// </summary>
internal static class MissionCli
{
    /// <summary>Exit code for a bad mission file or bad arguments.</summary>
    public const int UsageError = 2;

    /// <summary>Parses <paramref name="args"/> and runs the mission.</summary>
    /// <param name="args">The command line.</param>
    /// <param name="output">Standard output: progress, summary, help.</param>
    /// <param name="error">Standard error: what was wrong with the arguments or the mission file.</param>
    /// <param name="isTerminal">Whether <paramref name="output"/> is a terminal (live status line) rather than a pipe or file (plain lines).</param>
    /// <param name="terminalWidth">The terminal's width, characters.</param>
    /// <param name="cancellationSignal">Which signal cancelled <paramref name="cancellation"/>, for the exit code; null: SIGINT.</param>
    /// <param name="cancellation">Ctrl-C or SIGTERM: stops the vehicle (the queue), then ends the run with what was recorded.</param>
    /// <returns>The exit code.</returns>
    public static int Run(string[] args, TextWriter output, TextWriter error, bool isTerminal = false, int terminalWidth = 120, Func<PosixSignal>? cancellationSignal = null, CancellationToken cancellation = default)
    {
        var mission = new Option<FileInfo?>("--mission", "-m")
        {
            Description = "The mission file (JSON) to run. Default: the embedded warehouse-loop mission (missions/warehouse-loop.json).",
            HelpName = "FILE",
            CustomParser = PathParser("--mission", path => new FileInfo(path)),
        };
        var virtualTime = new Option<bool>("--virtual-time")
        {
            Description = "Run on a virtual clock: as fast as possible, and the same every run for a given seed. Default: real time.",
        };
        var seed = new Option<int?>("--seed")
        {
            Description = "Override the mission's vehicle seed (sensor noise).",
            HelpName = "N",
            CustomParser = ParseSeed,
        };
        var outDir = new Option<DirectoryInfo>("--out", "-o")
        {
            Description = "The folder for trajectory.png, timing.png and run.jsonl (created if missing).",
            HelpName = "DIR",
            DefaultValueFactory = _ => new DirectoryInfo("out"),
            CustomParser = PathParser("--out", path => new DirectoryInfo(path)),
        };
        var root = new RootCommand(
            "Runs an AGV mission on the simulated steering-wheel vehicle: rows of movements on SimpleAgvInterface.Queue, "
            + "with obstacles, stop conditions and the SecurityCheck watchdog. Prints progress and a summary; writes a plot of "
            + "the path driven against the path planned, a tick-lateness histogram and a per-tick log. Exit code: 0 every row Done, "
            + "1 otherwise, 2 bad mission file or arguments, 130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM): "
            + "a signal stops the vehicle first, then the files and the summary are written.");
        root.Options.Add(mission);
        root.Options.Add(virtualTime);
        root.Options.Add(seed);
        root.Options.Add(outDir);
        root.Subcommands.Add(FleetCli.Create(output, error, cancellation));
        root.SetAction(parsed =>
        {
            var options = new MissionRunOptions
            {
                MissionPath = parsed.GetValue(mission)?.FullName,
                VirtualTime = parsed.GetValue(virtualTime),
                Seed = parsed.GetValue(seed),
                OutputDirectory = parsed.GetValue(outDir)?.FullName ?? "out",
                Progress = isTerminal ? ProgressMode.Live : ProgressMode.Plain,
                TerminalWidth = terminalWidth,
                Cancellation = cancellation,
                CancellationSignal = cancellationSignal,
            };
            try
            {
                return MissionRunner.Run(options, output).ExitCode;
            }
            catch (MissionException ex)
            {
                error.WriteLine(ex.Message);
                return UsageError;
            }
            catch (Exception ex) when (ex is IOException or UnauthorizedAccessException)
            {
                error.WriteLine($"The output folder '{options.OutputDirectory}' cannot be used: {ex.Message.TrimEnd('.')}; nothing was run.");
                return UsageError;
            }
        });

        ParseResult result = root.Parse(args);
        if (result.Errors.Count > 0)
        {
            foreach (ParseError e in result.Errors)
            {
                error.WriteLine(e.Message);
            }

            error.WriteLine("Run with --help for the usage.");
            return UsageError;
        }

        return result.Invoke(new InvocationConfiguration
        {
            Output = output,
            Error = error,
            EnableDefaultExceptionHandler = false,
            ProcessTerminationTimeout = null,
        });
    }

    /// <summary>
    /// A parser for a path option: not empty or blank (an output folder named " " is a mistake), with a
    /// plain message otherwise (System.CommandLine's own names the .NET type, <c>System.IO.FileInfo</c>).
    /// </summary>
    private static Func<ArgumentResult, T?> PathParser<T>(string option, Func<string, T> create)
        where T : class => result =>
    {
        if (result.Tokens.Count == 0)
        {
            return null; // System.CommandLine reports the missing value itself
        }

        string text = result.Tokens[^1].Value;
        if (!string.IsNullOrWhiteSpace(text))
        {
            try
            {
                return create(text);
            }
            catch (Exception ex) when (ex is ArgumentException or NotSupportedException or PathTooLongException)
            {
                // A path the platform cannot have; reported below.
            }
        }

        result.AddError($"{option} must be a path; '{text}' is not.");
        return null;
    };

    /// <summary>
    /// <c>--seed</c>: a whole number in the range of <see cref="int"/>, with a plain message otherwise
    /// (System.CommandLine's own names the .NET type, <c>System.Nullable`1[System.Int32]</c>).
    /// </summary>
    private static int? ParseSeed(ArgumentResult result)
    {
        if (result.Tokens.Count == 0)
        {
            return null; // System.CommandLine reports the missing value itself
        }

        string text = result.Tokens[^1].Value;
        if (int.TryParse(text, NumberStyles.AllowLeadingSign, CultureInfo.InvariantCulture, out int seed))
        {
            return seed;
        }

        result.AddError(string.Create(CultureInfo.InvariantCulture, $"--seed must be an integer from {int.MinValue} to {int.MaxValue}; '{text}' is not."));
        return null;
    }
}
