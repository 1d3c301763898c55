using System.Diagnostics;
using System.Runtime.InteropServices;
using System.Text;

namespace Clumsy.Sim.Tests;

/// <summary>
/// The real program in a process of its own: <c>dotnet clumsy.dll …</c>, the DLL this test project's
/// reference to src/Clumsy.Cli copies beside the tests. Standard output and error are collected; a
/// signal can be sent by process id; disposing kills the process (and what it started) if it still runs,
/// so that a failing test leaves nothing behind.
/// </summary>
internal sealed class ProgramProcess : IDisposable
{
    private readonly Process _process;
    private readonly StringBuilder _stdout = new();
    private readonly StringBuilder _stderr = new();

    private ProgramProcess(Process process)
    {
        _process = process;
    }

    /// <summary>The program's DLL, beside the test binaries.</summary>
    public static string ProgramDll => Path.Combine(AppContext.BaseDirectory, "clumsy.dll");

    /// <summary>The process id.</summary>
    public int Id => _process.Id;

    /// <summary>Whether the process has ended.</summary>
    public bool HasExited => _process.HasExited;

    /// <summary>What it printed on standard output so far.</summary>
    public string Stdout
    {
        get
        {
            lock (_stdout)
            {
                return _stdout.ToString();
            }
        }
    }

    /// <summary>What it printed on standard error so far.</summary>
    public string Stderr
    {
        get
        {
            lock (_stderr)
            {
                return _stderr.ToString();
            }
        }
    }

    /// <summary>Starts <c>dotnet clumsy.dll</c> with <paramref name="args"/> in <paramref name="workingDirectory"/>.</summary>
    public static ProgramProcess Start(string workingDirectory, params string[] args)
    {
        Assert.True(File.Exists(ProgramDll), $"{ProgramDll} is missing: the test project references src/Clumsy.Cli, whose build puts it there");
        var start = new ProcessStartInfo
        {
            FileName = FindDotnet(),
            WorkingDirectory = workingDirectory,
            RedirectStandardInput = true,
            RedirectStandardOutput = true,
            RedirectStandardError = true,
            UseShellExecute = false,
            StandardOutputEncoding = Encoding.UTF8,
            StandardErrorEncoding = Encoding.UTF8,
        };
        start.ArgumentList.Add(ProgramDll);
        foreach (string a in args)
        {
            start.ArgumentList.Add(a);
        }

        start.Environment["DOTNET_CLI_TELEMETRY_OPTOUT"] = "1";
        start.Environment["DOTNET_NOLOGO"] = "1";
        var process = new Process { StartInfo = start };
        var self = new ProgramProcess(process);
        process.OutputDataReceived += (_, e) => Append(self._stdout, e.Data);
        process.ErrorDataReceived += (_, e) => Append(self._stderr, e.Data);
        process.Start();
        process.StandardInput.Close();
        process.BeginOutputReadLine();
        process.BeginErrorReadLine();
        return self;
    }

    /// <summary>Sends a POSIX signal to the process by its id (kill(2)).</summary>
    /// <param name="signal">The signal's number: 2 SIGINT, 15 SIGTERM.</param>
    public void Signal(int signal)
    {
        if (Kill(_process.Id, signal) != 0)
        {
            throw new InvalidOperationException($"kill({_process.Id}, {signal}) failed: errno {Marshal.GetLastPInvokeError()}");
        }
    }

    /// <summary>Waits (bounded) for the process to end and its output to be read; returns whether it ended.</summary>
    public bool WaitForExit(TimeSpan bound)
    {
        if (!_process.WaitForExit(bound))
        {
            return false;
        }

        _process.WaitForExit(); // the end of the redirected streams
        return true;
    }

    /// <summary>The exit code, once it has ended.</summary>
    public int ExitCode => _process.ExitCode;

    /// <summary>Kills the process tree if it still runs.</summary>
    public void Dispose()
    {
        try
        {
            if (!_process.HasExited)
            {
                _process.Kill(entireProcessTree: true);
                _process.WaitForExit(TimeSpan.FromSeconds(30));
            }
        }
        catch (InvalidOperationException)
        {
            // it ended meanwhile
        }
        finally
        {
            _process.Dispose();
        }
    }

    private static void Append(StringBuilder sb, string? line)
    {
        if (line is not null)
        {
            lock (sb)
            {
                sb.Append(line).Append('\n');
            }
        }
    }

    private static string FindDotnet()
    {
        // dotnet test runs the test host with the dotnet it was started with.
        if (Environment.GetEnvironmentVariable("DOTNET_HOST_PATH") is { Length: > 0 } host && File.Exists(host))
        {
            return host;
        }

        if (Environment.ProcessPath is { } self && Path.GetFileNameWithoutExtension(self).Equals("dotnet", StringComparison.OrdinalIgnoreCase))
        {
            return self;
        }

        return "dotnet";
    }

    [DllImport("libc", EntryPoint = "kill", SetLastError = true)]
    private static extern int Kill(int pid, int signal);
}
