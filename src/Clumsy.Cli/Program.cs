using System.Runtime.InteropServices;
using Clumsy.Sim.Cli;

namespace Clumsy.Sim;

/// <summary>The mission runner's entry point: <c>dotnet run --project src/Clumsy.Cli -- [--mission FILE] [--virtual-time] [--seed N] [--out DIR]</c>.</summary>
internal static class Program
{
    /// <summary>Runs the mission the command line names (by default the embedded warehouse loop, in real time).</summary>
    /// <param name="args">The command line; see <c>--help</c>.</param>
    /// <returns>0 every row Done, 1 otherwise, 2 bad mission file or arguments, 130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM).</returns>
    private static int Main(string[] args)
    {
        using var interrupt = new CancellationTokenSource();
        int received = 0; // the first signal, as an int (PosixSignal) once one came

        // The first SIGINT (Ctrl-C) or SIGTERM stops the vehicle (queue stopped, drives zeroed) and lets the run
        // write what it recorded, then the program exits with 128 + the signal (the fleet command: OFFLINE, then 0).
        // context.Cancel keeps the runtime from ending the process before that. A second signal is left to its
        // default handling, which ends the process at once.
        void OnSignal(PosixSignalContext context)
        {
            if (Interlocked.CompareExchange(ref received, (int)context.Signal, 0) != 0)
            {
                return;
            }

            context.Cancel = true;
            interrupt.Cancel();
        }

        using PosixSignalRegistration sigint = PosixSignalRegistration.Create(PosixSignal.SIGINT, OnSignal);
        using PosixSignalRegistration sigterm = PosixSignalRegistration.Create(PosixSignal.SIGTERM, OnSignal);
        bool terminal = !Console.IsOutputRedirected;
        return MissionCli.Run(
            args,
            Console.Out,
            Console.Error,
            terminal,
            terminal ? TerminalWidth() : 120,
            cancellationSignal: () => (PosixSignal)Volatile.Read(ref received),
            cancellation: interrupt.Token);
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
