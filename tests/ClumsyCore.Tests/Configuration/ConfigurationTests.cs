using System.Diagnostics;
using System.Diagnostics.CodeAnalysis;
using System.Text;
using System.Text.Json;
using Cfg = ClumsyCore.Configuration;

namespace ClumsyCore.Tests.Configuration;

/// <summary>
/// <see cref="Cfg.conf"/> is process-global, so every test that reads or changes it runs in this collection,
/// never in parallel with each other.
/// </summary>
[CollectionDefinition("Configuration", DisableParallelization = true)]
[SuppressMessage("Naming", "CA1711:Identifiers should not have incorrect suffix", Justification = "xunit collection definitions are conventionally named *Collection.")]
public sealed class ConfigurationCollection
{
}

[Collection("Configuration")]
public sealed class ConfigurationTests : IDisposable
{
    private const string IntervalRange = "allowed 1–1000 ms (integer)";
    private const string TimeoutRange = "allowed 2–60000 ms (integer) and greater than DriveTaskInterval";
    private const string SpeedRange = "allowed greater than 0 and at most 10000 mm/s";

    private readonly List<string> _files = [];
    private readonly List<string> _directories = [];

    public ConfigurationTests() => Cfg.ResetToDefault();

    public void Dispose()
    {
        Cfg.ResetToDefault();
        foreach (string file in _files)
        {
            File.Delete(file);
        }

        foreach (string directory in _directories)
        {
            Directory.Delete(directory, recursive: true);
        }
    }

    // ---------------------------------------------------------------- helpers

    private string NewTempPath()
    {
        string path = Path.Combine(Path.GetTempPath(), $"clumsy-conf-test-{Guid.NewGuid():N}.json");
        _files.Add(path);
        return path;
    }

    private string WriteTemp(string content)
    {
        string path = NewTempPath();
        File.WriteAllText(path, content, new UTF8Encoding(encoderShouldEmitUTF8Identifier: false));
        return path;
    }

    /// <summary>Puts a recognisable, non-default configuration in force, so that "unchanged" can be checked with Assert.Same.</summary>
    private static Cfg ApplySentinel()
    {
        var sentinel = new Cfg { DriveTaskInterval = 7, DriveTaskTimeout = 77, basicSpeed = 777 };
        Cfg.Apply(sentinel);
        Assert.Same(sentinel, Cfg.conf);
        return sentinel;
    }

    private ConfigurationException AssertFileRefused(string json) => AssertPathRefused(WriteTemp(json));

    private static ConfigurationException AssertPathRefused(string path)
    {
        Cfg before = ApplySentinel();
        ConfigurationException ex = Assert.Throws<ConfigurationException>(() => Cfg.FromFile(path));
        Assert.Same(before, Cfg.conf);
        Assert.Equal(path, ex.FilePath);
        Assert.StartsWith($"Configuration file '{path}' was refused; the configuration in force is unchanged:\n", ex.Message, StringComparison.Ordinal);
        Assert.NotEmpty(ex.Problems);
        return ex;
    }

    /// <summary>Asserts that exactly one problem concerns <paramref name="key"/>, that it says all of <paramref name="fragments"/>, and that the message shows it.</summary>
    private static ConfigurationProblem AssertProblem(ConfigurationException ex, string key, params string[] fragments)
    {
        ConfigurationProblem problem = Assert.Single(ex.Problems, p => p.Key == key);
        foreach (string fragment in fragments)
        {
            Assert.Contains(fragment, problem.Message, StringComparison.Ordinal);
        }

        string line = key.Length == 0 ? $"\n  - {problem.Message}" : $"\n  - {key}: {problem.Message}";
        Assert.Contains(line, ex.Message, StringComparison.Ordinal);
        return problem;
    }

    // ---------------------------------------------------------------- defaults

    [Fact]
    public void Default_ValuesAre_20_300_600()
    {
        Assert.Equal(20, Cfg.Default.DriveTaskInterval);
        Assert.Equal(300, Cfg.Default.DriveTaskTimeout);
        Assert.Equal(600.0, Cfg.Default.basicSpeed);
    }

    [Fact]
    public void Default_MatchesEmbeddedResource()
    {
        using Stream? stream = typeof(Cfg).Assembly.GetManifestResourceStream("ClumsyCore.res.defaultconf.json");
        Assert.NotNull(stream);
        using JsonDocument doc = JsonDocument.Parse(stream);
        JsonElement root = doc.RootElement;

        Assert.Equal(root.GetProperty("DriveTaskInterval").GetInt32(), Cfg.Default.DriveTaskInterval);
        Assert.Equal(root.GetProperty("DriveTaskTimeout").GetInt32(), Cfg.Default.DriveTaskTimeout);
        Assert.Equal(root.GetProperty("basicSpeed").GetDouble(), Cfg.Default.basicSpeed);
        Assert.Equal(3, root.EnumerateObject().Count());
    }

    [Fact]
    public void Conf_AfterReset_IsDefault()
    {
        ApplySentinel();
        Cfg.ResetToDefault();
        Assert.Same(Cfg.Default, Cfg.conf);
        Assert.Equal(20, Cfg.conf.DriveTaskInterval);
        Assert.Equal(300, Cfg.conf.DriveTaskTimeout);
        Assert.Equal(600.0, Cfg.conf.basicSpeed);
    }

    [Fact]
    public void Spans_AreTheMillisecondValues()
    {
        Assert.Equal(TimeSpan.FromMilliseconds(20), Cfg.Default.DriveTaskIntervalSpan);
        Assert.Equal(TimeSpan.FromMilliseconds(300), Cfg.Default.DriveTaskTimeoutSpan);

        var c = new Cfg { DriveTaskInterval = 7, DriveTaskTimeout = 1234 };
        Assert.Equal(TimeSpan.FromMilliseconds(7), c.DriveTaskIntervalSpan);
        Assert.Equal(TimeSpan.FromMilliseconds(1234), c.DriveTaskTimeoutSpan);
    }

    [Fact]
    public void Constructor_StartsFromDefaults_InitOverrides()
    {
        var c = new Cfg { basicSpeed = 123.5 };
        Assert.Equal(20, c.DriveTaskInterval);
        Assert.Equal(300, c.DriveTaskTimeout);
        Assert.Equal(123.5, c.basicSpeed);
        Assert.NotSame(Cfg.Default, c);
    }

    [Theory]
    [InlineData(0)]
    [InlineData(-1)]
    [InlineData(1001)]
    public void Init_IntervalOutOfRange_Throws(int value)
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => new Cfg { DriveTaskInterval = value });
        Assert.Contains(IntervalRange, ex.Message, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData(1)]
    [InlineData(60001)]
    public void Init_TimeoutOutOfRange_Throws(int value)
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => new Cfg { DriveTaskTimeout = value });
        Assert.Contains("allowed 2–60000 ms", ex.Message, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData(0.0)]
    [InlineData(-600.0)]
    [InlineData(10000.5)]
    [InlineData(double.NaN)]
    [InlineData(double.PositiveInfinity)]
    public void Init_SpeedOutOfRange_Throws(double value)
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => new Cfg { basicSpeed = value });
        Assert.Contains(SpeedRange, ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void ToString_ListsValues()
    {
        Assert.Equal("DriveTaskInterval=20 ms, DriveTaskTimeout=300 ms, basicSpeed=600 mm/s", Cfg.Default.ToString());
    }

    // ---------------------------------------------------------------- Apply / ResetToDefault

    [Fact]
    public void Apply_SetsConf_ResetRestoresDefault()
    {
        var c = new Cfg { DriveTaskInterval = 5, DriveTaskTimeout = 50, basicSpeed = 100 };
        Cfg.Apply(c);
        Assert.Same(c, Cfg.conf);
        Cfg.ResetToDefault();
        Assert.Same(Cfg.Default, Cfg.conf);
    }

    [Fact]
    public void Apply_TimeoutNotAboveInterval_ThrowsAndLeavesConf()
    {
        Cfg before = ApplySentinel();
        var bad = new Cfg { DriveTaskInterval = 500 }; // default timeout 300 <= 500
        var ex = Assert.Throws<ArgumentException>(() => Cfg.Apply(bad));
        Assert.Contains("DriveTaskTimeout (300) must be greater than DriveTaskInterval (500)", ex.Message, StringComparison.Ordinal);
        Assert.Same(before, Cfg.conf);
    }

    // ---------------------------------------------------------------- valid files

    [Fact]
    public void FromFile_OverridingOneKey_KeepsOtherDefaults()
    {
        string path = WriteTemp("""{ "DriveTaskInterval": 10 }""");
        Cfg result = Cfg.FromFile(path);

        Assert.Same(result, Cfg.conf);
        Assert.NotSame(Cfg.Default, result);
        Assert.Equal(10, result.DriveTaskInterval);
        Assert.Equal(300, result.DriveTaskTimeout);
        Assert.Equal(600.0, result.basicSpeed);
    }

    [Fact]
    public void FromFile_OverridingSpeed_KeepsDefaultTimes()
    {
        Cfg result = Cfg.FromFile(WriteTemp("""{"basicSpeed": 450.25}"""));
        Assert.Same(result, Cfg.conf);
        Assert.Equal(20, result.DriveTaskInterval);
        Assert.Equal(300, result.DriveTaskTimeout);
        Assert.Equal(450.25, result.basicSpeed);
    }

    [Fact]
    public void FromFile_OverridesEmbeddedDefaults_NotCurrentConf()
    {
        Cfg.FromFile(WriteTemp("""{"DriveTaskInterval": 50, "DriveTaskTimeout": 5000, "basicSpeed": 100}"""));
        Assert.Equal(50, Cfg.conf.DriveTaskInterval);

        Cfg second = Cfg.FromFile(WriteTemp("""{"basicSpeed": 200}"""));
        Assert.Equal(20, second.DriveTaskInterval);
        Assert.Equal(300, second.DriveTaskTimeout);
        Assert.Equal(200.0, second.basicSpeed);
        Assert.Same(second, Cfg.conf);
    }

    [Fact]
    public void FromFile_EmptyObject_GivesDefaultValues()
    {
        ApplySentinel();
        Cfg result = Cfg.FromFile(WriteTemp("{}"));
        Assert.Same(result, Cfg.conf);
        Assert.Equal(20, result.DriveTaskInterval);
        Assert.Equal(300, result.DriveTaskTimeout);
        Assert.Equal(600.0, result.basicSpeed);
    }

    [Fact]
    public void FromFile_UpperBoundaries_Accepted()
    {
        Cfg result = Cfg.FromFile(WriteTemp("""{"DriveTaskInterval": 1000, "DriveTaskTimeout": 60000, "basicSpeed": 10000}"""));
        Assert.Equal(1000, result.DriveTaskInterval);
        Assert.Equal(60000, result.DriveTaskTimeout);
        Assert.Equal(10000.0, result.basicSpeed);
    }

    [Fact]
    public void FromFile_LowerBoundaries_Accepted()
    {
        Cfg result = Cfg.FromFile(WriteTemp("""{"DriveTaskInterval": 1, "DriveTaskTimeout": 2, "basicSpeed": 0.001}"""));
        Assert.Equal(1, result.DriveTaskInterval);
        Assert.Equal(2, result.DriveTaskTimeout);
        Assert.Equal(0.001, result.basicSpeed);
    }

    [Theory]
    [InlineData("20.0", 20)]
    [InlineData("2e1", 20)]
    [InlineData("1.5E2", 150)]
    public void FromFile_IntervalWholeNumberInDecimalNotation_Accepted(string literal, int expected)
    {
        Cfg result = Cfg.FromFile(WriteTemp($$"""{"DriveTaskInterval": {{literal}}}"""));
        Assert.Equal(expected, result.DriveTaskInterval);
    }

    [Fact]
    public void FromFile_Utf8ByteOrderMark_Accepted()
    {
        string path = NewTempPath();
        File.WriteAllText(path, """{"DriveTaskInterval": 15}""", new UTF8Encoding(encoderShouldEmitUTF8Identifier: true));
        Assert.Equal(0xEF, File.ReadAllBytes(path)[0]);

        Assert.Equal(15, Cfg.FromFile(path).DriveTaskInterval);
    }

    [Fact]
    public void FromFile_ExactlyOneMiB_Accepted()
    {
        string json = """{"DriveTaskInterval": 25}""";
        string path = WriteTemp(json + new string(' ', (1024 * 1024) - json.Length));
        Assert.Equal(1024 * 1024, new FileInfo(path).Length);

        Assert.Equal(25, Cfg.FromFile(path).DriveTaskInterval);
    }

    // ---------------------------------------------------------------- path problems

    [Fact]
    public void FromFile_NullPath_ThrowsArgumentException()
    {
        Cfg before = ApplySentinel();
        Assert.Throws<ArgumentNullException>(() => Cfg.FromFile(null!));
        Assert.Same(before, Cfg.conf);
    }

    [Theory]
    [InlineData("")]
    [InlineData("   ")]
    public void FromFile_EmptyPath_ThrowsArgumentException(string path)
    {
        Cfg before = ApplySentinel();
        Assert.Throws<ArgumentException>(() => Cfg.FromFile(path));
        Assert.Same(before, Cfg.conf);
    }

    [Fact]
    public void FromFile_MissingFile_ThrowsNamingPath()
    {
        string path = NewTempPath();
        Assert.False(File.Exists(path));

        ConfigurationException ex = AssertPathRefused(path);
        AssertProblem(ex, "", "not found");
        Assert.Contains(path, ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void FromFile_Directory_ThrowsNamingPath()
    {
        string dir = Directory.CreateTempSubdirectory("clumsy-conf-test-").FullName;
        _directories.Add(dir);

        ConfigurationException ex = AssertPathRefused(dir);
        AssertProblem(ex, "", "is a directory");
        Assert.Contains(dir, ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void FromFile_100MBFile_RefusedForSizeWithoutReading()
    {
        string path = NewTempPath();
        using (var fs = new FileStream(path, FileMode.CreateNew, FileAccess.Write))
        {
            fs.SetLength(100_000_000);
        }

        Assert.Equal(100_000_000, new FileInfo(path).Length);
        ConfigurationException ex = AssertPathRefused(path);
        AssertProblem(ex, "", "100000000 bytes", "limit of 1048576 bytes (1 MiB)");
        Assert.Single(ex.Problems);
    }

    [Fact]
    public void FromFile_OneByteOverOneMiB_RefusedForSize()
    {
        string json = """{"DriveTaskInterval": 25}""";
        string path = WriteTemp(json + new string(' ', (1024 * 1024) + 1 - json.Length));
        Assert.Equal((1024 * 1024) + 1, new FileInfo(path).Length);

        ConfigurationException ex = AssertPathRefused(path);
        AssertProblem(ex, "", "1048577 bytes", "limit of 1048576 bytes (1 MiB)");
    }

    [Fact]
    public void FromFile_DevZero_RefusedForSizeAfterOneMiB()
    {
        if (!OperatingSystem.IsLinux())
        {
            return; // /dev/zero: says it is 0 bytes long and never ends
        }

        ConfigurationException ex = AssertPathRefused("/dev/zero");
        AssertProblem(ex, "", "larger than the limit of 1048576 bytes (1 MiB); it was not read entirely.");
    }

    [Fact]
    public void FromFile_EndlessFifo_RefusedForSizeAfterOneMiB()
    {
        if (!OperatingSystem.IsLinux())
        {
            return;
        }

        string dir = Directory.CreateTempSubdirectory("clumsy-conf-test-").FullName;
        _directories.Add(dir);
        string fifo = Path.Combine(dir, "conf.fifo");
        using (Process mkfifo = Process.Start("mkfifo", [fifo]))
        {
            mkfifo.WaitForExit();
        }

        // `yes` writes to the FIFO without end; it dies of SIGPIPE once the reader has closed its end.
        using Process yes = Process.Start("sh", ["-c", $"exec yes > '{fifo}'"]);
        try
        {
            ConfigurationException ex = AssertPathRefused(fifo);
            AssertProblem(ex, "", "larger than the limit of 1048576 bytes (1 MiB); it was not read entirely.");
            yes.WaitForExit();
        }
        finally
        {
            if (!yes.HasExited)
            {
                yes.Kill();
            }
        }
    }

    // ---------------------------------------------------------------- malformed JSON

    [Fact]
    public void FromFile_MalformedJson_ThrowsWithLineAndPosition()
    {
        ConfigurationException ex = AssertFileRefused("{\n  \"DriveTaskInterval\": 20,\n  \"basicSpeed\": 6oo\n}");
        AssertProblem(ex, "", "malformed JSON at line 3, position ");
        Assert.IsAssignableFrom<JsonException>(ex.InnerException);
        Assert.Single(ex.Problems);
    }

    [Fact]
    public void FromFile_EmptyFile_RefusedAsMalformed()
    {
        ConfigurationException ex = AssertFileRefused("");
        AssertProblem(ex, "", "malformed JSON");
    }

    [Theory]
    [InlineData("""{"DriveTaskInterval": 20,}""")]
    [InlineData("""{"DriveTaskInterval": 20 // tick""" + "\n}")]
    [InlineData("""{"basicSpeed": NaN}""")]
    [InlineData("""{"basicSpeed": Infinity}""")]
    [InlineData("""{"basicSpeed": -Infinity}""")]
    [InlineData("""{'DriveTaskInterval': 20}""")]
    [InlineData("""{DriveTaskInterval: 20}""")]
    [InlineData("""{"DriveTaskInterval": 020}""")]
    [InlineData("""{} {}""")]
    [InlineData("""{"DriveTaskInterval": 20""")]
    public void FromFile_NonStrictJson_RefusedAsMalformed(string json)
    {
        ConfigurationException ex = AssertFileRefused(json);
        AssertProblem(ex, "", "malformed JSON at line 1, position ");
        Assert.Single(ex.Problems);
    }

    [Fact]
    public void FromFile_InvalidUtf8_RefusedNamingPosition()
    {
        string path = NewTempPath();
        File.WriteAllBytes(path, [.. "{\n  \"basic"u8, 0xFF, .. "Speed\": 600}"u8]);

        ConfigurationException ex = AssertPathRefused(path);
        AssertProblem(ex, "", "not valid UTF-8", "0xFF", "line 2, position 9");
    }

    [Fact]
    public void FromFile_KeyWithLoneSurrogateEscape_RefusedCleanly()
    {
        ConfigurationException ex = AssertFileRefused("""{"basicSpeed\uD800": 600}""");
        AssertProblem(ex, "", "a key cannot be decoded");
    }

    [Fact]
    public void FromFile_ValueWithLoneSurrogateEscape_RefusedAsWrongType()
    {
        ConfigurationException ex = AssertFileRefused("""{"basicSpeed": "6\uD800"}""");
        AssertProblem(ex, "basicSpeed", "expected a number but got a string \"6\\uD800\"");
    }

    [Fact]
    public void FromFile_EmptyKey_RefusedAsUnknown()
    {
        ConfigurationException ex = AssertFileRefused("""{"": 20}""");
        AssertProblem(ex, "", "unknown key \"\"", "the known keys are DriveTaskInterval, DriveTaskTimeout, basicSpeed");
    }

    [Fact]
    public void FromFile_DeeplyNestedInput_RefusedCleanly()
    {
        string json = """{"DriveTaskInterval": """ + new string('[', 100_000) + new string(']', 100_000) + "}";
        ConfigurationException ex = AssertFileRefused(json);
        AssertProblem(ex, "", "malformed JSON", "depth");
    }

    [Fact]
    public void FromFile_ModeratelyNestedValue_RefusedAsWrongType()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": [[[[20]]]]}""");
        AssertProblem(ex, "DriveTaskInterval", "expected a number but got an array [[[[20]]]]", IntervalRange);
    }

    [Theory]
    [InlineData("[]", "an array")]
    [InlineData("[{\"DriveTaskInterval\": 20}]", "an array")]
    [InlineData("20", "a number 20")]
    [InlineData("\"DriveTaskInterval\"", "a string")]
    [InlineData("null", "null")]
    [InlineData("true", "a boolean true")]
    public void FromFile_RootNotObject_Refused(string json, string kind)
    {
        ConfigurationException ex = AssertFileRefused(json);
        AssertProblem(ex, "", "the JSON root must be an object", $"but it is {kind}");
    }

    // ---------------------------------------------------------------- keys

    [Fact]
    public void FromFile_UnknownKey_ThrowsListingKnownKeys()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskPeriod": 20}""");
        ConfigurationProblem p = AssertProblem(ex, "DriveTaskPeriod",
            "unknown key", "the known keys are DriveTaskInterval, DriveTaskTimeout, basicSpeed", "case-sensitive");
        Assert.DoesNotContain("Did you mean", p.Message, StringComparison.Ordinal);
    }

    [Theory]
    [InlineData("drivetaskinterval", "DriveTaskInterval")]
    [InlineData("DRIVETASKTIMEOUT", "DriveTaskTimeout")]
    [InlineData("BasicSpeed", "basicSpeed")]
    [InlineData(" basicSpeed", "basicSpeed")]
    public void FromFile_WrongCaseKey_ThrowsWithSpellingHint(string key, string known)
    {
        ConfigurationException ex = AssertFileRefused($$"""{"{{key}}": 20}""");
        AssertProblem(ex, key, "unknown key", "case-sensitive", $"Did you mean '{known}'?");
    }

    [Fact]
    public void FromFile_DuplicateKey_Refused()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": 20, "basicSpeed": 1, "DriveTaskInterval": 30}""");
        AssertProblem(ex, "DriveTaskInterval", "appears 2 times", "only once");
        Assert.Single(ex.Problems);
    }

    [Fact]
    public void FromFile_DuplicateKeyViaEscape_Refused()
    {
        ConfigurationException ex = AssertFileRefused("""{"basicSpeed": 100, "basic\u0053peed": 200}""");
        AssertProblem(ex, "basicSpeed", "appears 2 times");
    }

    [Fact]
    public void FromFile_KeyWithNewline_MessageKeepsOneLinePerProblem()
    {
        ConfigurationException ex = AssertFileRefused("""{"Drive\nTaskInterval": 20}""");
        Assert.Single(ex.Problems);
        Assert.Equal("Drive\nTaskInterval", ex.Problems[0].Key);
        Assert.Equal(2, ex.Message.Split('\n').Length);
        Assert.Contains("  - Drive\\u000aTaskInterval: unknown key", ex.Message, StringComparison.Ordinal);
    }

    // ---------------------------------------------------------------- DriveTaskInterval

    [Fact]
    public void FromFile_IntervalZero_ThrowsNamingRange()
    {
        string path = WriteTemp("""{"DriveTaskInterval": 0}""");
        ConfigurationException ex = AssertPathRefused(path);
        Assert.Equal(
            $"Configuration file '{path}' was refused; the configuration in force is unchanged:\n" +
            "  - DriveTaskInterval: 0 is out of range; allowed 1–1000 ms (integer).",
            ex.Message);
        Assert.Equal(new ConfigurationProblem("DriveTaskInterval", "0 is out of range; allowed 1–1000 ms (integer)."), Assert.Single(ex.Problems));
    }

    [Fact]
    public void FromFile_IntervalNegative_ThrowsNamingRange()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": -5}""");
        AssertProblem(ex, "DriveTaskInterval", "-5 is out of range", IntervalRange);
    }

    [Fact]
    public void FromFile_Interval1001_ThrowsNamingRange()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": 1001, "DriveTaskTimeout": 5000}""");
        AssertProblem(ex, "DriveTaskInterval", "1001 is out of range", IntervalRange);
        Assert.Single(ex.Problems);
    }

    [Fact]
    public void FromFile_IntervalFractional_ThrowsNotInteger()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": 20.5}""");
        AssertProblem(ex, "DriveTaskInterval", "20.5 is not an integer", IntervalRange);
    }

    [Fact]
    public void FromFile_IntervalTinyFraction_ThrowsNotInteger()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": 20.0000000000000001}""");
        AssertProblem(ex, "DriveTaskInterval", "20.0000000000000001 is not an integer", IntervalRange);
    }

    [Theory]
    [InlineData("2147483648")]
    [InlineData("-2147483649")]
    [InlineData("99999999999999999999999999999999999999")]
    [InlineData("1e400")]
    public void FromFile_IntervalOverflowsInt_ThrowsNamingRange(string literal)
    {
        ConfigurationException ex = AssertFileRefused($$"""{"DriveTaskInterval": {{literal}}}""");
        AssertProblem(ex, "DriveTaskInterval", $"{literal} is out of range", IntervalRange);
    }

    [Theory]
    [InlineData("\"20\"", "a string \"20\"")]
    [InlineData("true", "a boolean true")]
    [InlineData("false", "a boolean false")]
    [InlineData("null", "null")]
    [InlineData("[20]", "an array [20]")]
    [InlineData("{\"ms\": 20}", "an object")]
    public void FromFile_IntervalWrongType_ThrowsNamingRange(string literal, string got)
    {
        ConfigurationException ex = AssertFileRefused($$"""{"DriveTaskInterval": {{literal}}}""");
        AssertProblem(ex, "DriveTaskInterval", $"expected a number but got {got}", IntervalRange);
    }

    [Fact]
    public void FromFile_Interval1000WithDefaultTimeout_RefusedByMergedRule()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": 1000}""");
        ConfigurationProblem p = AssertProblem(ex, "DriveTaskTimeout");
        Assert.Equal("300 (the default) must be greater than DriveTaskInterval (1000); allowed 1001–60000 ms (integer).", p.Message);
        Assert.Single(ex.Problems);
    }

    // ---------------------------------------------------------------- DriveTaskTimeout

    [Fact]
    public void FromFile_TimeoutEqualToInterval_ThrowsNamingBothValues()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskInterval": 50, "DriveTaskTimeout": 50}""");
        ConfigurationProblem p = AssertProblem(ex, "DriveTaskTimeout");
        Assert.Equal("50 must be greater than DriveTaskInterval (50); allowed 51–60000 ms (integer).", p.Message);
    }

    [Fact]
    public void FromFile_TimeoutBelowDefaultInterval_ThrowsNamingBothValues()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskTimeout": 10}""");
        ConfigurationProblem p = AssertProblem(ex, "DriveTaskTimeout");
        Assert.Equal("10 must be greater than DriveTaskInterval (20, the default); allowed 21–60000 ms (integer).", p.Message);
    }

    [Fact]
    public void FromFile_Timeout60001_ThrowsNamingRange()
    {
        ConfigurationException ex = AssertFileRefused("""{"DriveTaskTimeout": 60001}""");
        AssertProblem(ex, "DriveTaskTimeout", "60001 is out of range", TimeoutRange);
        Assert.Single(ex.Problems);
    }

    [Theory]
    [InlineData("0")]
    [InlineData("1")]
    [InlineData("-300")]
    public void FromFile_TimeoutTooSmall_ThrowsNamingRange(string literal)
    {
        ConfigurationException ex = AssertFileRefused($$"""{"DriveTaskTimeout": {{literal}}}""");
        AssertProblem(ex, "DriveTaskTimeout", $"{literal} is out of range", TimeoutRange);
        Assert.Single(ex.Problems);
    }

    [Theory]
    [InlineData("\"300\"", "a string \"300\"")]
    [InlineData("300.5", null)]
    [InlineData("null", "null")]
    public void FromFile_TimeoutWrongType_ThrowsNamingRange(string literal, string? got)
    {
        ConfigurationException ex = AssertFileRefused($$"""{"DriveTaskTimeout": {{literal}}}""");
        AssertProblem(ex, "DriveTaskTimeout", got is null ? $"{literal} is not an integer" : $"expected a number but got {got}", TimeoutRange);
    }

    // ---------------------------------------------------------------- basicSpeed

    [Theory]
    [InlineData("0")]
    [InlineData("-0")]
    [InlineData("-600")]
    [InlineData("1e308")]
    [InlineData("10000.001")]
    [InlineData("1e400")]
    [InlineData("-1e400")]
    public void FromFile_SpeedOutOfRange_ThrowsNamingRange(string literal)
    {
        ConfigurationException ex = AssertFileRefused($$"""{"basicSpeed": {{literal}}}""");
        ConfigurationProblem p = AssertProblem(ex, "basicSpeed", $"{literal} is out of range", SpeedRange);
        Assert.Equal($"{literal} is out of range; {SpeedRange}.", p.Message);
    }

    [Theory]
    [InlineData("\"600\"", "a string \"600\"")]
    [InlineData("true", "a boolean true")]
    [InlineData("null", "null")]
    [InlineData("[600]", "an array [600]")]
    public void FromFile_SpeedWrongType_ThrowsNamingRange(string literal, string got)
    {
        ConfigurationException ex = AssertFileRefused($$"""{"basicSpeed": {{literal}}}""");
        AssertProblem(ex, "basicSpeed", $"expected a number but got {got}", SpeedRange);
    }

    // ---------------------------------------------------------------- several problems

    [Fact]
    public void FromFile_SeveralProblems_AllListedInOneException()
    {
        string path = WriteTemp("""{"DriveTaskInterval": 0, "DriveTaskTimeout": "x", "basicSpeed": -1, "speed": 5}""");
        ConfigurationException ex = AssertPathRefused(path);

        Assert.Equal(["DriveTaskInterval", "DriveTaskTimeout", "basicSpeed", "speed"], ex.Problems.Select(p => p.Key));
        string[] lines = ex.Message.Split('\n');
        Assert.Equal(5, lines.Length);
        Assert.Equal("  - DriveTaskInterval: 0 is out of range; allowed 1–1000 ms (integer).", lines[1]);
        Assert.StartsWith("  - DriveTaskTimeout: expected a number but got a string \"x\"", lines[2], StringComparison.Ordinal);
        Assert.Equal($"  - basicSpeed: -1 is out of range; {SpeedRange}.", lines[3]);
        Assert.StartsWith("  - speed: unknown key", lines[4], StringComparison.Ordinal);
    }

    // ---------------------------------------------------------------- Parse

    [Fact]
    public void Parse_Valid_ReturnsMergedValues_DoesNotChangeConf()
    {
        Cfg before = ApplySentinel();
        Cfg parsed = Cfg.Parse("""{"DriveTaskTimeout": 1000}""", "test string");
        Assert.Same(before, Cfg.conf);
        Assert.Equal(20, parsed.DriveTaskInterval);
        Assert.Equal(1000, parsed.DriveTaskTimeout);
        Assert.Equal(600.0, parsed.basicSpeed);
    }

    [Fact]
    public void Parse_Invalid_ThrowsNamingSource()
    {
        Cfg before = ApplySentinel();
        var ex = Assert.Throws<ConfigurationException>(() => Cfg.Parse("""{"DriveTaskInterval": 1001}""", "command line"));
        Assert.Same(before, Cfg.conf);
        Assert.Null(ex.FilePath);
        Assert.Equal(
            "Configuration 'command line' was refused:\n  - DriveTaskInterval: 1001 is out of range; allowed 1–1000 ms (integer).",
            ex.Message);
    }

    [Fact]
    public void Parse_Null_Throws()
    {
        Assert.Throws<ArgumentNullException>(() => Cfg.Parse(null!, "x"));
        Assert.Throws<ArgumentNullException>(() => Cfg.Parse("{}", null!));
    }

    [Fact]
    public void Parse_ExactlyOneMiB_Accepted_OneByteMore_Refused()
    {
        // Mutation testing: no test sat on the limit itself (a > made >= survived).
        string json = """{"DriveTaskTimeout": 1000}""";
        string atLimit = json + new string(' ', (1024 * 1024) - json.Length);
        Assert.Equal(1000, Cfg.Parse(atLimit, "at the limit").DriveTaskTimeout);
        var ex = Assert.Throws<ConfigurationException>(() => Cfg.Parse(atLimit + " ", "one byte over"));
        AssertProblem(ex, "", "1048577 bytes", "limit of 1048576 bytes");
    }

    [Theory]
    [InlineData("""{"DriveTaskInterval": 1}""", 1)]
    [InlineData("""{"DriveTaskInterval": 1000, "DriveTaskTimeout": 60000}""", 1000)]
    public void Parse_IntervalAtItsRangeEdges_Accepted(string json, int interval) =>
        Assert.Equal(interval, Cfg.Parse(json, "edge").DriveTaskInterval);

    [Theory]
    [InlineData("""{"DriveTaskInterval": 0}""", "DriveTaskInterval")]
    [InlineData("""{"DriveTaskInterval": 2147483648}""", "DriveTaskInterval")]
    [InlineData("""{"DriveTaskInterval": -2147483649}""", "DriveTaskInterval")]
    public void Parse_IntervalJustOutsideItsRangeOrAnInt_Refused(string json, string key)
    {
        var ex = Assert.Throws<ConfigurationException>(() => Cfg.Parse(json, "edge"));
        Assert.Contains(ex.Problems, p => p.Key == key);
    }

    [Fact]
    public void Parse_LargerThanOneMiB_RefusedForSize()
    {
        var ex = Assert.Throws<ConfigurationException>(() => Cfg.Parse("{}" + new string(' ', 1024 * 1024), "big"));
        AssertProblem(ex, "", "1048578 bytes", "limit of 1048576 bytes");
    }

    // ---------------------------------------------------------------- exception type

    [Fact]
    public void ConfigurationException_GeneralConstructors_HaveNoProblems()
    {
        var inner = new InvalidOperationException("inner");
        var a = new ConfigurationException();
        var b = new ConfigurationException("msg");
        var c = new ConfigurationException("msg", inner);

        Assert.Empty(a.Problems);
        Assert.Null(a.FilePath);
        Assert.Equal("msg", b.Message);
        Assert.Empty(b.Problems);
        Assert.Same(inner, c.InnerException);
        Assert.Empty(c.Problems);
    }

    // ---------------------------------------------------------------- concurrency

    [Fact]
    public async Task Conf_ReadWhileFromFileSwaps_AlwaysSeesAConsistentConfiguration()
    {
        string a = WriteTemp("""{"DriveTaskInterval": 10, "DriveTaskTimeout": 100, "basicSpeed": 100}""");
        string b = WriteTemp("""{"DriveTaskInterval": 30, "DriveTaskTimeout": 900, "basicSpeed": 900}""");
        using var stop = new CancellationTokenSource();
        int inconsistent = 0;
        long reads = 0;

        Task[] readers = Enumerable.Range(0, 2).Select(_ => Task.Run(() =>
        {
            while (!stop.IsCancellationRequested)
            {
                Cfg c = Cfg.conf;
                bool ok = (c.DriveTaskInterval, c.DriveTaskTimeout, c.basicSpeed) is (10, 100, 100.0) or (30, 900, 900.0) or (20, 300, 600.0);
                if (!ok)
                {
                    Interlocked.Increment(ref inconsistent);
                }

                Interlocked.Increment(ref reads);
            }
        })).ToArray();

        // Make sure the readers are running before the swaps start.
        Assert.True(SpinWait.SpinUntil(() => Interlocked.Read(ref reads) > 0, TimeSpan.FromSeconds(10)));
        for (int i = 0; i < 200; i++)
        {
            Cfg.FromFile(i % 2 == 0 ? a : b);
        }

        await stop.CancelAsync();
        await Task.WhenAll(readers);
        Assert.Equal(0, inconsistent);
        Assert.True(reads > 0);
        Assert.Equal(900.0, Cfg.conf.basicSpeed); // the last file applied was b
    }
}
