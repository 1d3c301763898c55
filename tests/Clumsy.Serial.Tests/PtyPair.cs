using System.Diagnostics;
using System.Text;

namespace Clumsy.Serial.Tests;

/// <summary>
/// Two pseudo-terminals joined by socat (<c>socat -d -d pty,raw,echo=0,link=A pty,raw,echo=0,link=B</c>):
/// what is written to one end is read from the other, through a real tty on each side. Started by
/// the test, stopped by it (killed by its process id) on Dispose.
/// </summary>
internal sealed class PtyPair : IDisposable
{
    private readonly Process _socat;
    private readonly DirectoryInfo _dir;
    private readonly StringBuilder _log = new();

    private PtyPair(Process socat, DirectoryInfo dir, string a, string b)
    {
        _socat = socat;
        _dir = dir;
        A = a;
        B = b;
    }

    /// <summary>The host's end (the vehicle's serial port).</summary>
    public string A { get; }

    /// <summary>The controller's end.</summary>
    public string B { get; }

    /// <summary>socat's process id.</summary>
    public int ProcessId => _socat.Id;

    /// <summary>Starts socat and waits (at most 10 s) until both ends exist and it relays.</summary>
    public static PtyPair Start()
    {
        string socat = new[] { "/usr/bin/socat", "/usr/local/bin/socat", "/bin/socat" }.FirstOrDefault(File.Exists)
            ?? throw new InvalidOperationException("socat is not installed (apt-get install -y socat; .ci/run installs it)");
        DirectoryInfo dir = Directory.CreateTempSubdirectory("clumsy-pty-");
        string a = Path.Combine(dir.FullName, "a");
        string b = Path.Combine(dir.FullName, "b");
        var psi = new ProcessStartInfo(socat)
        {
            RedirectStandardError = true,
            RedirectStandardOutput = true,
            UseShellExecute = false,
        };
        foreach (string arg in new[] { "-d", "-d", $"pty,raw,echo=0,link={a}", $"pty,raw,echo=0,link={b}" })
        {
            psi.ArgumentList.Add(arg);
        }

        var p = Process.Start(psi) ?? throw new InvalidOperationException("socat did not start");
        var pair = new PtyPair(p, dir, a, b);
        using var relaying = new ManualResetEventSlim();
        p.ErrorDataReceived += (_, e) =>
        {
            if (e.Data is null)
            {
                return;
            }

            lock (pair._log)
            {
                pair._log.AppendLine(e.Data);
            }

            if (e.Data.Contains("starting data transfer loop", StringComparison.Ordinal))
            {
                try
                {
                    relaying.Set();
                }
                catch (ObjectDisposedException)
                {
                }
            }
        };
        p.BeginErrorReadLine();
        p.BeginOutputReadLine();
        if (!relaying.Wait(TimeSpan.FromSeconds(10)) || !File.Exists(a) || !File.Exists(b))
        {
            string log = pair.Log;
            pair.Dispose();
            throw new InvalidOperationException($"socat did not set up the pty pair within 10 s:\n{log}");
        }

        return pair;
    }

    /// <summary>What socat logged.</summary>
    public string Log
    {
        get
        {
            lock (_log)
            {
                return _log.ToString();
            }
        }
    }

    /// <summary>Kills socat by its process id and waits for it (at most 5 s); removes the links.</summary>
    public void Dispose()
    {
        try
        {
            if (!_socat.HasExited)
            {
                _socat.Kill();
            }

            _socat.WaitForExit(5000);
        }
        catch (InvalidOperationException)
        {
            // It had exited already.
        }

        _socat.Dispose();
        try
        {
            _dir.Delete(recursive: true);
        }
        catch (IOException)
        {
        }
    }
}
