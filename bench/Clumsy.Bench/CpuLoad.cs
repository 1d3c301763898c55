using System.Diagnostics;

namespace Clumsy.Bench;

/// <summary>
/// Loads every core with busy child processes (<c>/bin/sh</c> running an endless arithmetic loop)
/// for the "loaded" scenarios, and makes sure they die with the benchmark.
/// </summary>
/// <remarks>
/// Three layers make sure no busy process outlives the run: <see cref="Dispose"/> (in a
/// <c>finally</c>), <see cref="KillAll"/> from the Ctrl-C / SIGTERM / process-exit / unhandled-exception
/// hooks that <see cref="InstallExitHooks"/> installs, and the loop itself, which checks every few
/// milliseconds (<c>kill -0 $PPID</c>) that the benchmark process still exists and exits when it does
/// not — so even a SIGKILLed benchmark leaves nothing spinning.
/// </remarks>
internal sealed class CpuLoad : IDisposable
{
    /// <summary>The shell loop: spin in user space, and leave when the parent process has gone.</summary>
    private const string Script = "while kill -0 $PPID 2>/dev/null; do i=0; while [ $i -lt 20000 ]; do i=$((i+1)); done; done";

    private static readonly Lock s_lock = new();

    private static readonly List<Process> s_live = [];

    private readonly List<Process> _mine = [];

    private CpuLoad(int count)
    {
        try
        {
            for (int i = 0; i < count; i++)
            {
                var psi = new ProcessStartInfo("/bin/sh")
                {
                    UseShellExecute = false,
                    RedirectStandardInput = false,
                    RedirectStandardOutput = false,
                    RedirectStandardError = false,
                };
                psi.ArgumentList.Add("-c");
                psi.ArgumentList.Add(Script);
                Process p = Process.Start(psi) ?? throw new InvalidOperationException("could not start /bin/sh");
                lock (s_lock)
                {
                    s_live.Add(p);
                }

                _mine.Add(p);
            }
        }
        catch
        {
            Dispose();
            throw;
        }
    }

    /// <summary>How many busy processes run.</summary>
    public int Count => _mine.Count;

    /// <summary>Starts <paramref name="count"/> busy processes.</summary>
    public static CpuLoad Start(int count) => new(count);

    /// <summary>Hooks Ctrl-C, SIGTERM, process exit and unhandled exceptions to kill every busy process.</summary>
    public static void InstallExitHooks()
    {
        Console.CancelKeyPress += (_, _) => KillAll();
        AppDomain.CurrentDomain.ProcessExit += (_, _) => KillAll();
        AppDomain.CurrentDomain.UnhandledException += (_, _) => KillAll();
    }

    /// <summary>Kills every busy process still alive.</summary>
    public static void KillAll()
    {
        Process[] all;
        lock (s_lock)
        {
            all = s_live.ToArray();
            s_live.Clear();
        }

        foreach (Process p in all)
        {
            Kill(p);
        }
    }

    public void Dispose()
    {
        foreach (Process p in _mine)
        {
            lock (s_lock)
            {
                s_live.Remove(p);
            }

            Kill(p);
        }

        _mine.Clear();
    }

    private static void Kill(Process p)
    {
        try
        {
            if (!p.HasExited)
            {
                p.Kill(entireProcessTree: true);
                p.WaitForExit(2000);
            }
        }
        catch (Exception ex) when (ex is InvalidOperationException or System.ComponentModel.Win32Exception or NotSupportedException)
        {
            // Already gone.
        }
        finally
        {
            p.Dispose();
        }
    }
}
