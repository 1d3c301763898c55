using Clumsy.Sim.Cli;
using Xunit.Abstractions;
using static Clumsy.Sim.Tests.MissionTestSupport;

namespace Clumsy.Sim.Tests;

/// <summary>The command line, run in-process: options, exit codes, where messages go.</summary>
public sealed class CliTests(ITestOutputHelper output)
{
    [Fact]
    public void DefaultMission_VirtualTime_ExitsZero_SummaryAndFiles()
    {
        using var temp = new TempFolder();
        string outDir = Path.Combine(temp.Path, "out");

        (int exit, string stdout, string stderr) = Run("--virtual-time", "--out", outDir);

        Assert.Equal(0, exit);
        Assert.Equal(string.Empty, stderr);
        Assert.Contains("Mission 'Warehouse aisle loop'", stdout, StringComparison.Ordinal);
        Assert.Contains("4 of 4 rows Done", stdout, StringComparison.Ordinal);
        Assert.Contains("Tick statistics", stdout, StringComparison.Ordinal);
        Assert.DoesNotContain("\r", stdout, StringComparison.Ordinal); // not a terminal: plain lines, no status line redrawn in place
        AssertPng(Path.Combine(outDir, "trajectory.png"));
        AssertPng(Path.Combine(outDir, "timing.png"));
        Assert.True(new FileInfo(Path.Combine(outDir, "run.jsonl")).Length > 0);
    }

    [Fact]
    public void WatchdogStallMission_ExitsOne()
    {
        using var temp = new TempFolder();

        (int exit, string stdout, _) = Run("--mission", MissionFile("watchdog-stall.json"), "--virtual-time", "--out", Path.Combine(temp.Path, "o"));

        Assert.Equal(1, exit);
        Assert.Contains("DriveStoppedException (Watchdog)", stdout, StringComparison.Ordinal);
    }

    [Fact]
    public void Seed_OverridesTheMissionsSeed()
    {
        using var temp = new TempFolder();

        (int exit, string stdout, _) = Run("-m", MissionFile("action-throws.json"), "--virtual-time", "--seed", "42", "-o", Path.Combine(temp.Path, "o"));

        Assert.Equal(1, exit);
        Assert.Contains("seed 42", stdout, StringComparison.Ordinal);
    }

    [Fact]
    public void Help_PrintsUsage_ExitsZero()
    {
        (int exit, string stdout, string stderr) = Run("--help");
        output.WriteLine(stdout);

        Assert.Equal(0, exit);
        Assert.Equal(string.Empty, stderr);
        foreach (string option in new[] { "--mission", "--virtual-time", "--seed", "--out", "--help" })
        {
            Assert.Contains(option, stdout, StringComparison.Ordinal);
        }

        Assert.Contains("Usage:", stdout, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData("--bogus")]
    [InlineData("--seed", "many")]
    [InlineData("--seed")]
    [InlineData("extra-argument")]
    public void BadArguments_ExitTwo_MessageOnStderr(params string[] args)
    {
        (int exit, string stdout, string stderr) = Run(args);
        output.WriteLine(stderr);

        Assert.Equal(MissionCli.UsageError, exit);
        Assert.Equal(string.Empty, stdout);
        Assert.Contains("--help", stderr, StringComparison.Ordinal);
    }

    [Fact]
    public void BadMissionFile_ExitTwo_MessageOnStderr_NothingWritten()
    {
        using var temp = new TempFolder();
        string path = temp.Write("bad.json", """{ "name": "m", "rows": [ { "name": "r", "actions": [ { "type": "warp" } ] } ] }""");
        string outDir = Path.Combine(temp.Path, "out");

        (int exit, string stdout, string stderr) = Run("--mission", path, "--virtual-time", "--out", outDir);

        Assert.Equal(2, exit);
        Assert.Equal(string.Empty, stdout);
        Assert.Contains(path, stderr, StringComparison.Ordinal);
        Assert.Contains("row 0 'r', action 0 (warp), field 'type': unknown action type 'warp'", stderr, StringComparison.Ordinal);
        Assert.False(Directory.Exists(outDir));
    }

    [Fact]
    public void OutputFolderUnusable_ExitTwo()
    {
        using var temp = new TempFolder();
        string blocker = temp.Write("a-file", "not a folder");

        (int exit, _, string stderr) = Run("--virtual-time", "--out", Path.Combine(blocker, "out"));

        Assert.Equal(2, exit);
        Assert.Contains("cannot be used", stderr, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData("abc")]
    [InlineData("1.5")]
    [InlineData("99999999999")]
    public void Seed_NotAnInteger_PlainMessage(string value)
    {
        (int exit, string stdout, string stderr) = Run("--seed", value);
        output.WriteLine(stderr);

        Assert.Equal(MissionCli.UsageError, exit);
        Assert.Equal(string.Empty, stdout);
        Assert.StartsWith($"--seed must be an integer from -2147483648 to 2147483647; '{value}' is not.", stderr, StringComparison.Ordinal);
        Assert.DoesNotContain("System.", stderr, StringComparison.Ordinal);
        Assert.DoesNotContain("Int32", stderr, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData("--mission", "")]
    [InlineData("--out", "")]
    [InlineData("--out", " ")]
    public void PathOption_Empty_PlainMessage(string option, string value)
    {
        (int exit, string stdout, string stderr) = Run(option, value, "--virtual-time");
        output.WriteLine(stderr);

        Assert.Equal(MissionCli.UsageError, exit);
        Assert.Equal(string.Empty, stdout);
        Assert.StartsWith($"{option} must be a path; '{value}' is not.", stderr, StringComparison.Ordinal);
        Assert.DoesNotContain("System.", stderr, StringComparison.Ordinal);
    }

    [Fact]
    public void MissionWithByteOrderMark_Runs()
    {
        using var temp = new TempFolder();
        string path = Path.Combine(temp.Path, "bom.json");
        File.WriteAllBytes(path, [0xEF, 0xBB, 0xBF, .. """{ "name": "with BOM", "rows": [ { "name": "r", "actions": [ { "type": "wait", "duration": 100 } ] } ] }"""u8]);

        (int exit, string stdout, string stderr) = Run("--mission", path, "--virtual-time", "--out", Path.Combine(temp.Path, "out"));

        Assert.Equal(string.Empty, stderr);
        Assert.Equal(0, exit);
        Assert.Contains("Mission 'with BOM'", stdout, StringComparison.Ordinal);
    }

    /// <summary>Case name; the mission file's bytes (null: the case names the path itself); a fragment of the one line on stderr.</summary>
    public static TheoryData<string, byte[]?, string> BadInput => new()
    {
        { "invalid UTF-8", [.. """{ "name": "Stra"""u8, 0xDF, .. """e", "rows": [] }"""u8], "line 1, position 16: the file is not valid UTF-8 (byte 0xDF); save it as UTF-8." },
        { "lone surrogate", """{ "name": "m\uD800", "rows": [] }"""u8.ToArray(), "line 1, position 11: a string contains \\uD800, half of a surrogate pair without its other half" },
        { "/dev/zero", null, "the file is larger than the limit of 1048576 bytes (1 MiB); it was not read entirely." },
        { "directory", null, "it is a directory, not a file; give the path of a mission file (JSON)." },
    };

    [Theory]
    [MemberData(nameof(BadInput))]
    public void BadMissionInput_ExitTwo_OneLineNamingTheFile_NoStackTrace(string name, byte[]? content, string fragment)
    {
        if (name == "/dev/zero" && !OperatingSystem.IsLinux())
        {
            return;
        }

        using var temp = new TempFolder();
        string path = name switch
        {
            "/dev/zero" => "/dev/zero",
            "directory" => Directory.CreateDirectory(Path.Combine(temp.Path, "a-folder")).FullName,
            _ => Path.Combine(temp.Path, "bad.json"),
        };
        if (content is not null)
        {
            File.WriteAllBytes(path, content);
        }

        string outDir = Path.Combine(temp.Path, "out");

        (int exit, string stdout, string stderr) = Run("--mission", path, "--virtual-time", "--out", outDir);
        output.WriteLine(stderr);

        Assert.Equal(MissionCli.UsageError, exit);
        Assert.Equal(string.Empty, stdout);
        Assert.StartsWith($"Mission '{path}'", stderr, StringComparison.Ordinal);
        Assert.Contains(fragment, stderr, StringComparison.Ordinal);
        Assert.Single(stderr.Split('\n', StringSplitOptions.RemoveEmptyEntries));
        Assert.False(Directory.Exists(outDir));
    }

    [Fact]
    public void OutputFolderNotWritable_ExitTwo_BeforeAnythingMoves()
    {
        if (!OperatingSystem.IsLinux())
        {
            return;
        }

        // A folder that exists but where no file can be created, even by root (tests may run as root, which ignores file modes).
        const string folder = "/sys/kernel";
        Assert.True(Directory.Exists(folder));

        (int exit, string stdout, string stderr) = Run("--virtual-time", "--out", folder);
        output.WriteLine(stderr);

        Assert.Equal(MissionCli.UsageError, exit);
        Assert.Equal(string.Empty, stdout); // no header: the mission did not start
        Assert.StartsWith($"The output folder '{folder}' cannot be used: no file can be written in it (", stderr, StringComparison.Ordinal);
        Assert.EndsWith("); nothing was run." + Environment.NewLine, stderr, StringComparison.Ordinal);
    }

    private static (int Exit, string Stdout, string Stderr) Run(params string[] args)
    {
        var stdout = new StringWriter();
        var stderr = new StringWriter();
        int exit = MissionCli.Run(args, stdout, stderr);
        return (exit, stdout.ToString(), stderr.ToString());
    }
}
