using Clumsy.Sim.Cli;

namespace Clumsy.Sim;

/// <summary>The mission runner's entry point: <c>dotnet run --project src/Clumsy.Cli -- [--mission FILE] [--virtual-time] [--seed N] [--out DIR]</c>.</summary>
internal static class Program
{
    /// <summary>Runs the mission the command line names (by default the embedded warehouse loop, in real time).</summary>
    /// <param name="args">The command line; see <c>--help</c>.</param>
    /// <returns>0 every row Done, 1 otherwise, 2 bad mission file or arguments, 130 interrupted (Ctrl-C).</returns>
    private static int Main(string[] args)
    {
        using var interrupt = new CancellationTokenSource();
        Console.CancelKeyPress += (_, e) =>
        {
            // The first Ctrl-C stops the queue (drives zeroed) and lets the run write what it recorded; a second one kills the process.
            e.Cancel = !interrupt.IsCancellationRequested;
            interrupt.Cancel();
        };
        bool terminal = !Console.IsOutputRedirected;
        return MissionCli.Run(args, Console.Out, Console.Error, terminal, terminal ? TerminalWidth() : 120, interrupt.Token);
    }

    private static int TerminalWidth()
    {
        try
        {
            return Console.WindowWidth > 0 ? Console.WindowWidth : 120;
        }
        catch (IOException)
        {
            return 120;
        }
    }
}
