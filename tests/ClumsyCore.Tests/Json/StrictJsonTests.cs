using System.Text;
using System.Text.Json;

namespace ClumsyCore.Tests.Json;

/// <summary>The strict JSON layer both the configuration and the mission reader stand on.</summary>
public sealed class StrictJsonTests : IDisposable
{
    private readonly string _folder = Directory.CreateTempSubdirectory("clumsy-strictjson-").FullName;

    public void Dispose() => Directory.Delete(_folder, recursive: true);

    private static JsonDocument Parse(string json, bool checkStringValues = true) =>
        StrictJson.Parse(Encoding.UTF8.GetBytes(json), "file", "an object", checkStringValues);

    private static StrictJsonException Refused(byte[] utf8, bool checkStringValues = true) =>
        Assert.Throws<StrictJsonException>(() => StrictJson.Parse(utf8, "file", "an object", checkStringValues).Dispose());

    private static StrictJsonException Refused(string json, bool checkStringValues = true) => Refused(Encoding.UTF8.GetBytes(json), checkStringValues);

    // ---------------------------------------------------------------- Parse

    [Fact]
    public void Parse_ByteOrderMark_IsSkipped()
    {
        byte[] withBom = [0xEF, 0xBB, 0xBF, .. """{"a": 1}"""u8];
        using JsonDocument doc = StrictJson.Parse(withBom, "file", "an object");
        Assert.Equal(1, doc.RootElement.GetProperty("a").GetInt32());
    }

    [Fact]
    public void Parse_AtTheSizeLimit_Accepted_OneByteMore_Refused()
    {
        string json = """{"a": 1}""";
        string atLimit = json + new string(' ', StrictJson.MaxBytes - json.Length);
        using (Parse(atLimit))
        {
        }

        StrictJsonException ex = Refused(atLimit + " ", checkStringValues: true);
        Assert.Equal("the file is 1048577 bytes (1 MiB), larger than the limit of 1048576 bytes (1 MiB); it was not read", ex.Problem);
        Assert.Null(ex.Line);
    }

    [Fact]
    public void Parse_InvalidUtf8_GivesTheByteWithLineAndPosition()
    {
        StrictJsonException ex = Refused([.. "{\n  \"na"u8, 0xDF, .. "me\": 1}"u8]);
        Assert.Equal("the file is not valid UTF-8 (byte 0xDF)", ex.Problem);
        Assert.Equal((2L, 6L), (ex.Line, ex.Position));
        Assert.Equal("the file is not valid UTF-8 (byte 0xDF) at line 2, position 6; save it as UTF-8", ex.Describe(inlineLocation: true));
        Assert.Equal("the file is not valid UTF-8 (byte 0xDF); save it as UTF-8", ex.Describe(inlineLocation: false));
    }

    [Fact]
    public void Parse_Malformed_OneBasedLocation_DetailWithoutTheReadersOwnLocation()
    {
        StrictJsonException ex = Refused("{\n  \"a\": 6oo\n}");
        Assert.Equal("malformed JSON", ex.Problem);
        Assert.Equal(2L, ex.Line);
        Assert.Equal(9L, ex.Position);
        Assert.DoesNotContain("LineNumber", ex.Detail, StringComparison.Ordinal);
        Assert.False(ex.Detail!.EndsWith('.'));
        Assert.IsAssignableFrom<JsonException>(ex.InnerException);
    }

    [Theory]
    [InlineData("""{"a": 1,}""")]
    [InlineData("""{"a": 1 // comment""" + "\n}")]
    [InlineData("""{'a': 1}""")]
    [InlineData("""{"a": NaN}""")]
    [InlineData("""{} {}""")]
    [InlineData("""{"a": 1""")]
    public void Parse_NonStrictJson_RefusedAsMalformed(string json) => Assert.Equal("malformed JSON", Refused(json).Problem);

    [Theory]
    [InlineData("")]
    [InlineData(" \r\n\t")]
    public void Parse_Empty_Refused(string json)
    {
        StrictJsonException ex = Refused(json);
        Assert.Equal("malformed JSON: the file is empty; it must be an object", ex.Describe(inlineLocation: true));
    }

    [Fact]
    public void Parse_NestedToTheLimit_Accepted_OneLevelDeeper_Refused()
    {
        using (Parse(new string('[', StrictJson.MaxDepth) + new string(']', StrictJson.MaxDepth)))
        {
        }

        StrictJsonException ex = Refused(new string('[', StrictJson.MaxDepth + 1) + new string(']', StrictJson.MaxDepth + 1));
        Assert.Equal("malformed JSON", ex.Problem);
        Assert.Contains("nested deeper than 16 levels", ex.Detail, StringComparison.Ordinal);
        Assert.Equal((1L, 17L), (ex.Line, ex.Position));
    }

    [Fact]
    public void Parse_VeryDeepInput_RefusedWithoutCrashing() =>
        Assert.Equal("malformed JSON", Refused(new string('[', 100_000) + new string(']', 100_000)).Problem);

    [Fact]
    public void Parse_LoneSurrogateInAKey_RefusedEvenWhenValuesAreNotChecked()
    {
        StrictJsonException ex = Refused("""{"a\uD800": 1}""", checkStringValues: false);
        Assert.Equal("a string contains \\uD800, half of a surrogate pair without its other half", ex.Problem);
        Assert.Equal("a key cannot be decoded", ex.Hint);
        Assert.Equal((1L, 2L), (ex.Line, ex.Position));
    }

    [Fact]
    public void Parse_LoneSurrogateInAValue_RefusedOnlyWhenValuesAreChecked()
    {
        StrictJsonException ex = Refused("""{"a": "x\uDC00"}""");
        Assert.Equal("a string contains \\uDC00, half of a surrogate pair without its other half", ex.Problem);
        Assert.Null(ex.Hint);
        Assert.Equal((1L, 7L), (ex.Line, ex.Position));

        using (Parse("""{"a": "x\uDC00"}""", checkStringValues: false))
        {
        }
    }

    [Theory]
    [InlineData("""{"a": "\uD83D\uDE00"}""")]
    [InlineData("""{"a": "C:\\uD800"}""")]
    [InlineData("""{"a": "\u00e9\n"}""")]
    public void Parse_WholePairsAndEscapedBackslashes_Accepted(string json)
    {
        using (Parse(json))
        {
        }
    }

    // ---------------------------------------------------------------- CheckProperties and Suggest

    [Fact]
    public void CheckProperties_UnknownAndRepeatedKeys_InTheOrderTheyFirstAppear()
    {
        using JsonDocument doc = Parse("""{"speeed": 1, "b": 1, "c": 1, "b": 2, "c\u0000": 1, "b": 3, "speeed": 2}""");
        IReadOnlyList<StrictJsonPropertyProblem> problems = StrictJson.CheckProperties(doc.RootElement, ["speed", "b", "c"]);
        Assert.Equal(
            [new("speeed", Unknown: true, 2, "speed"), new("b", Unknown: false, 3, null), new("c\0", Unknown: true, 1, "c")],
            problems);
    }

    [Fact]
    public void CheckProperties_KeyRepeatedThroughAnEscape_IsTheSameKey()
    {
        using JsonDocument doc = Parse("""{"basicSpeed": 1, "basic\u0053peed": 2}""");
        Assert.Equal([new("basicSpeed", Unknown: false, 2, null)], StrictJson.CheckProperties(doc.RootElement, ["basicSpeed"]));
    }

    [Fact]
    public void CheckProperties_KnownKeysOnce_NoProblem()
    {
        using JsonDocument doc = Parse("""{"a": 1, "b": {"a": 1, "a": 2}}""");
        Assert.Empty(StrictJson.CheckProperties(doc.RootElement, ["a", "b"]));
    }

    [Theory]
    [InlineData("drivetaskinterval", "DriveTaskInterval")]
    [InlineData(" basicSpeed", "basicSpeed")]
    [InlineData("basespeeed", "basespeed")]
    [InlineData("DriveTaskPeriod", null)]
    [InlineData("speed", null)]
    [InlineData("", null)]
    public void Suggest_OnlyWhatIsNearEnoughToBeATypo(string name, string? expected) =>
        Assert.Equal(expected, StrictJson.Suggest(name, ["DriveTaskInterval", "DriveTaskTimeout", "basicSpeed", "basespeed"]));

    // ---------------------------------------------------------------- ReadFile

    [Fact]
    public void ReadFile_ReturnsTheBytesAsTheyAre()
    {
        string path = Path.Combine(_folder, "a.json");
        byte[] content = [0xEF, 0xBB, 0xBF, .. "{}"u8];
        File.WriteAllBytes(path, content);
        Assert.Equal(content, StrictJson.ReadFile(path, "a test file"));
    }

    [Fact]
    public void ReadFile_ExactlyTheLimit_Read_OneByteMore_RefusedWithoutReading()
    {
        string path = Path.Combine(_folder, "big.json");
        File.WriteAllBytes(path, new byte[StrictJson.MaxBytes]);
        Assert.Equal(StrictJson.MaxBytes, StrictJson.ReadFile(path, "a test file").Length);

        File.WriteAllBytes(path, new byte[StrictJson.MaxBytes + 1]);
        StrictJsonException ex = Assert.Throws<StrictJsonException>(() => StrictJson.ReadFile(path, "a test file"));
        Assert.Equal("the file is 1048577 bytes (1 MiB), larger than the limit of 1048576 bytes (1 MiB); it was not read", ex.Problem);
    }

    [Fact]
    public void ReadFile_FileWithoutALength_StopsAfterTheLimit()
    {
        if (!OperatingSystem.IsLinux())
        {
            return;
        }

        StrictJsonException ex = Assert.Throws<StrictJsonException>(() => StrictJson.ReadFile("/dev/zero", "a test file"));
        Assert.Equal("the file is larger than the limit of 1048576 bytes (1 MiB); it was not read entirely", ex.Problem);
    }

    [Fact]
    public void ReadFile_Missing_SaysSo()
    {
        StrictJsonException file = Assert.Throws<StrictJsonException>(() => StrictJson.ReadFile(Path.Combine(_folder, "none.json"), "a test file"));
        Assert.Equal("the file does not exist (not found)", file.Problem);
        Assert.IsType<FileNotFoundException>(file.InnerException);

        StrictJsonException folder = Assert.Throws<StrictJsonException>(() => StrictJson.ReadFile(Path.Combine(_folder, "none", "a.json"), "a test file"));
        Assert.Equal("the file does not exist (its folder was not found)", folder.Problem);
    }

    [Fact]
    public void ReadFile_Directory_NamesWhatIsExpected()
    {
        StrictJsonException ex = Assert.Throws<StrictJsonException>(() => StrictJson.ReadFile(_folder, "a test file"));
        Assert.Equal("it is a directory, not a file; give the path of a test file (JSON)", ex.Problem);
    }
}
