using System.Diagnostics;
using System.Text;

namespace Clumsy.Packaging.Tests;

/// <summary>What a command printed and how it ended.</summary>
/// <param name="ExitCode">The exit code.</param>
/// <param name="Stdout">Standard output.</param>
/// <param name="Stderr">Standard error.</param>
internal sealed record CommandResult(int ExitCode, string Stdout, string Stderr)
{
    /// <summary>Both streams, for a log or a failure message.</summary>
    public string Both => Stdout + (Stderr.Length == 0 ? string.Empty : "\n[stderr]\n" + Stderr);
}

/// <summary>
/// Runs dotnet (and the installed tool) as a user would, in a clean environment: none of the
/// MSBuild variables of the <c>dotnet test</c> that runs these tests, NuGet's packages in the
/// test's own folder, no build servers left running, and at a lower priority than the other
/// test processes that share the machine.
/// </summary>
internal static class Dotnet
{
    /// <summary>The dotnet executable that runs these tests.</summary>
    public static string Executable { get; } = FindDotnet();

    /// <summary>Runs <c>dotnet</c> with <paramref name="args"/>.</summary>
    public static CommandResult Run(string workingDirectory, TimeSpan timeout, IReadOnlyDictionary<string, string> environment, params string[] args)
        => Exec(Executable, args, workingDirectory, timeout, environment);

    /// <summary>Runs <paramref name="file"/> with <paramref name="args"/>; kills it (and what it started) after <paramref name="timeout"/>.</summary>
    public static CommandResult Exec(string file, IReadOnlyList<string> args, string workingDirectory, TimeSpan timeout, IReadOnlyDictionary<string, string> environment)
    {
        var start = new ProcessStartInfo
        {
            WorkingDirectory = workingDirectory,
            RedirectStandardInput = true,
            RedirectStandardOutput = true,
            RedirectStandardError = true,
            UseShellExecute = false,
            StandardOutputEncoding = Encoding.UTF8,
            StandardErrorEncoding = Encoding.UTF8,
        };

        // nice: the builds here must not starve the timing tests that run beside them.
        if (OperatingSystem.IsLinux() && File.Exists("/usr/bin/nice"))
        {
            start.FileName = "/usr/bin/nice";
            start.ArgumentList.Add("-n");
            start.ArgumentList.Add("10");
            start.ArgumentList.Add(file);
        }
        else
        {
            start.FileName = file;
        }

        foreach (string a in args)
        {
            start.ArgumentList.Add(a);
        }

        foreach (string key in start.Environment.Keys.ToList())
        {
            // The dotnet test that runs us sets MSBuild's own paths and node settings; a user's shell has none of them.
            if (key.StartsWith("MSBUILD", StringComparison.OrdinalIgnoreCase) || key.StartsWith("_MSBUILD", StringComparison.OrdinalIgnoreCase)
                || key.StartsWith("VSTEST", StringComparison.OrdinalIgnoreCase) || key.Equals("MSBuildExtensionsPath", StringComparison.OrdinalIgnoreCase)
                || key.Equals("MSBuildSDKsPath", StringComparison.OrdinalIgnoreCase))
            {
                start.Environment.Remove(key);
            }
        }

        start.Environment["DOTNET_CLI_TELEMETRY_OPTOUT"] = "1";
        start.Environment["DOTNET_NOLOGO"] = "1";
        start.Environment["DOTNET_SKIP_FIRST_TIME_EXPERIENCE"] = "1";
        start.Environment["DOTNET_CLI_USE_MSBUILD_SERVER"] = "0";
        start.Environment["MSBUILDDISABLENODEREUSE"] = "1";
        start.Environment["UseSharedCompilation"] = "false";
        foreach ((string key, string value) in environment)
        {
            start.Environment[key] = value;
        }

        var stdout = new StringBuilder();
        var stderr = new StringBuilder();
        using var process = new Process { StartInfo = start };
        process.OutputDataReceived += (_, e) =>
        {
            if (e.Data is not null)
            {
                lock (stdout)
                {
                    stdout.Append(e.Data).Append('\n');
                }
            }
        };
        process.ErrorDataReceived += (_, e) =>
        {
            if (e.Data is not null)
            {
                lock (stderr)
                {
                    stderr.Append(e.Data).Append('\n');
                }
            }
        };
        process.Start();
        process.StandardInput.Close();
        process.BeginOutputReadLine();
        process.BeginErrorReadLine();
        if (!process.WaitForExit(timeout))
        {
            process.Kill(entireProcessTree: true);
            process.WaitForExit();
            throw new TimeoutException($"'{file} {string.Join(' ', args)}' did not finish within {timeout.TotalSeconds:0} s and was killed. It printed:\n{Tail(stdout + "\n" + stderr)}");
        }

        process.WaitForExit(); // the end of the redirected streams
        lock (stdout)
        {
            lock (stderr)
            {
                return new CommandResult(process.ExitCode, stdout.ToString(), stderr.ToString());
            }
        }
    }

    /// <summary>The last part of a long output, for a message.</summary>
    public static string Tail(string text, int chars = 6000) => text.Length <= chars ? text : "…" + text[^chars..];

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
}
