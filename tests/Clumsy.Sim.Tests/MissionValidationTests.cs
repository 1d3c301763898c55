using System.Text;
using Clumsy.Sim.Missions;

namespace Clumsy.Sim.Tests;

/// <summary>Bad mission files get one clear MissionException naming file, row, action and field — before anything moves.</summary>
public sealed class MissionValidationTests
{
    private const string GoodLine = """{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600 }""";

    /// <summary>A two-row mission whose second row's second action is <paramref name="action"/>.</summary>
    private static string WithAction(string action, string top = "") => $$"""
        {
          "name": "test mission",{{top}}
          "rows": [
            { "name": "first", "actions": [ { "type": "wait", "duration": 100 } ] },
            { "name": "second", "actions": [ { "type": "steer", "angle": 0 }, {{action}} ] }
          ]
        }
        """;

    /// <summary>A mission with a good line and <paramref name="top"/> added at the top level.</summary>
    private static string WithTop(string top) => WithAction(GoodLine, top);

    /// <summary>Case name; file content; expected row, action, field (null: none); a fragment of the message.</summary>
    public static TheoryData<string, string, int?, int?, string?, string> BadMissions => new()
    {
        { "unknown key", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeeed": 600 }"""), 1, 1, "basespeeed", "did you mean 'basespeed'?" },
        { "wrong type", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": "fast" }"""), 1, 1, "basespeed", "must be a number; it is a string (\"fast\")" },
        { "missing required", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "basespeed": 600 }"""), 1, 1, "dstY", "required field is missing" },
        { "not finite", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1e999, "dstY": 0, "basespeed": 600 }"""), 1, 1, "dstX", "is not a finite number" },
        { "null value", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "lookahead": null }"""), 1, 1, "lookahead", "must be a number; it is null" },
        { "movement's own range check", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 0 }"""), 1, 1, "basespeed", "must be non-zero" },
        { "tuning out of range", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "lookahead": 10 }"""), 1, 1, "lookahead", "between 50 and 20000" },
        { "src equals dst", WithAction("""{ "type": "line", "srcX": 5, "srcY": 5, "dstX": 5, "dstY": 5, "basespeed": 600 }"""), 1, 1, "dstX", "src equals dst" },
        { "steer angle out of range", WithAction("""{ "type": "steer", "angle": 2 }"""), 1, 1, "angle", "±π/2" },
        { "wait duration negative", WithAction("""{ "type": "wait", "duration": -1 }"""), 1, 1, "duration", "between 0 and 86400000" },
        { "stall duration out of range", WithAction("""{ "type": "stall", "duration": 0 }"""), 1, 1, "duration", "between 1 and 600000" },
        { "fail without message", WithAction("""{ "type": "fail" }"""), 1, 1, "message", "required field is missing" },
        { "unknown action type", WithAction("""{ "type": "jump", "height": 3 }"""), 1, 1, "type", "unknown action type 'jump'" },
        { "path without segments", WithAction("""{ "type": "path", "basespeed": 600, "segments": [] }"""), 1, 1, "segments", "segments" },
        { "path segment of unknown type", WithAction("""{ "type": "path", "basespeed": 600, "segments": [ { "type": "spiral" } ] }"""), 1, 1, "segments[0].type", "unknown segment type 'spiral'" },
        { "path segments that do not join", WithAction("""{ "type": "path", "basespeed": 600, "segments": [ { "type": "line", "x0": 0, "y0": 0, "x1": 1000, "y1": 0 }, { "type": "line", "x0": 1500, "y0": 0, "x1": 2000, "y1": 0 } ] }"""), 1, 1, "segments", "segment 1 starts at (1500, 0) but segment 0 ends at (1000, 0)" },
        { "path arc radius out of range", WithAction("""{ "type": "path", "basespeed": 600, "segments": [ { "type": "arc", "cx": 0, "cy": 0, "radius": 1, "startAngle": 0, "endAngle": 1 } ] }"""), 1, 1, "segments[0]", "radius must be between 10 and 10000000" },
        { "path arc by ends without turn", WithAction("""{ "type": "path", "basespeed": 600, "segments": [ { "type": "arc", "x0": 0, "y0": 0, "x1": 1000, "y1": 1000, "radius": 1000 } ] }"""), 1, 1, "segments[0].turn", "\"left\" or \"right\"" },
        { "path nurbs with a bad knot vector", WithAction("""{ "type": "path", "basespeed": 600, "segments": [ { "type": "nurbs", "degree": 2, "controlPoints": [ { "x": 0, "y": 0 }, { "x": 1000, "y": 0 }, { "x": 2000, "y": 500 } ], "knots": [ 0, 0, 1, 1 ] } ] }"""), 1, 1, "segments[0]", "knot vector must have controlPoints + degree + 1 = 6 values" },
        { "path coordinate overflowing", WithAction("""{ "type": "path", "basespeed": 600, "segments": [ { "type": "line", "x0": -1e308, "y0": 0, "x1": 1e308, "y1": 0 } ] }"""), 1, 1, "segments[0].x0", "out of range" },
        { "path tuning out of range", WithAction("""{ "type": "path", "basespeed": 600, "lateralAcceleration": 1, "segments": [ { "type": "line", "x0": 0, "y0": 0, "x1": 1000, "y1": 0 } ] }"""), 1, 1, "lateralAcceleration", "between 10 and 10000" },
        { "action without type", WithAction("""{ "srcX": 0 }"""), 1, 1, "type", "required field is missing" },
        { "action not an object", WithAction("42"), 1, 1, null, "an action must be a JSON object" },
        { "duplicate key", WithAction("""{ "type": "wait", "duration": 1, "duration": 2 }"""), 1, 1, "duration", "given twice" },
        { "unknown condition type", WithAction("""{ "type": "wait", "duration": 100, "until": [ { "type": "lidar" } ] }"""), 1, 1, "until[0].type", "unknown condition type 'lidar'" },
        { "condition field wrong", WithAction("""{ "type": "wait", "duration": 100, "until": [ { "type": "obstacle", "distThres": -5 } ] }"""), 1, 1, "until[0].distThres", "must be positive" },
        { "timeout ms out of range", WithAction("""{ "type": "wait", "duration": 100, "until": [ { "type": "timeout", "ms": 0 } ] }"""), 1, 1, "until[0].ms", "out of range" },
        { "onObstacle without obstacle condition", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "onObstacle": { "waitClear": { "distClear": 800 } } }"""), 1, 1, "onObstacle", "no obstacle condition" },
        { "onObstacle waitClear range", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "until": [ { "type": "obstacle", "distThres": 500 } ], "onObstacle": { "waitClear": { "distClear": 800, "holdTime": -5 } } }"""), 1, 1, "onObstacle.waitClear.holdTime", "between 0 and 600000" },
        { "onObstacle distClear below distThres", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "until": [ { "type": "obstacle", "distThres": 500 } ], "onObstacle": { "waitClear": { "distClear": 300 } } }"""), 1, 1, "onObstacle.waitClear", "less than the obstacle condition's distThres" },
        { "fixed threshold and field margin together", WithAction("""{ "type": "wait", "duration": 100, "until": [ { "type": "obstacle", "distThres": 500, "margin": 50 } ] }"""), 1, 1, "until[0].margin", "belongs to the protective field" },
        { "protective field margin out of range", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "until": [ { "type": "obstacle", "margin": -1 } ] }"""), 1, 1, "until[0].margin", "margin" },
        { "protective field deceleration out of range", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "until": [ { "type": "obstacle", "deceleration": 1e6 } ] }"""), 1, 1, "until[0].deceleration", "deceleration" },
        { "onObstacle distClear inside the field at rest", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "until": [ { "type": "obstacle", "margin": 150 } ], "onObstacle": { "waitClear": { "distClear": 150 } } }"""), 1, 1, "onObstacle.waitClear", "not more than the protective field at standstill (its margin, 150 mm)" },
        { "onObstacle unknown key", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": 600, "until": [ { "type": "obstacle", "distThres": 500 } ], "onObstacle": { "waitClear": { "distClear": 800 }, "resum": true } }"""), 1, 1, "onObstacle.resum", "did you mean 'resume'?" },
        { "empty rows", """{ "name": "m", "rows": [] }""", null, null, "rows", "is empty" },
        { "missing rows", """{ "name": "m" }""", null, null, "rows", "required field is missing" },
        { "empty actions", """{ "name": "m", "rows": [ { "name": "lonely", "actions": [] } ] }""", 0, null, "actions", "is empty" },
        { "unknown row key", """{ "name": "m", "rows": [ { "name": "r", "actoins": [] } ] }""", 0, null, "actoins", "did you mean 'actions'?" },
        { "unknown top-level key", WithTop("\n  \"vehicel\": {},"), null, null, "vehicel", "did you mean 'vehicle'?" },
        { "vehicle option out of range", WithTop("\n  \"vehicle\": { \"poseNoise\": -1 },"), null, null, "vehicle.poseNoise", "PoseNoise = -1 is out of range" },
        { "localisation rate out of range", WithTop("\n  \"vehicle\": { \"localizationRate\": 2000 },"), null, null, "vehicle.localizationRate", "LocalizationRate = 2000 is out of range" },
        { "backlash out of range", WithTop("\n  \"vehicle\": { \"steeringBacklash\": -0.01 },"), null, null, "vehicle.steeringBacklash", "SteeringBacklash = -0.01 is out of range" },
        { "fusion gain out of range", WithTop("\n  \"vehicle\": { \"odometryFusionGain\": 1.5 },"), null, null, "vehicle.odometryFusionGain", "OdometryFusionGain = 1.5 is out of range" },
        { "vehicle seed not an integer", WithTop("\n  \"vehicle\": { \"seed\": 1.5 },"), null, null, "vehicle.seed", "not a whole number" },
        { "start not finite", WithTop("\n  \"start\": { \"x\": 1e400 },"), null, null, "start.x", "is not a finite number" },
        { "obstacle radius", WithTop("\n  \"obstacles\": [ { \"x\": 1, \"y\": 2, \"radius\": 0 } ],"), null, null, "obstacles[0].radius", "positive" },
        { "obstacle disappears before it appears", WithTop("\n  \"obstacles\": [ { \"x\": 1, \"y\": 2, \"radius\": 100, \"appearAt\": 5000, \"disappearAt\": 4000 } ],"), null, null, "obstacles[0].disappearAt", "is not after appearAt" },
        { "line coordinates whose difference overflows", WithAction("""{ "type": "line", "srcX": -1e308, "srcY": 0, "dstX": 1e308, "dstY": 0, "basespeed": 600 }"""), 1, 1, "srcX", "-1E+308 is out of range; it must be between -1000000000 and 1000000000 mm" },
        { "line dst beyond the coordinate bound", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 1e308, "basespeed": 600 }"""), 1, 1, "dstY", "1E+308 is out of range; it must be between -1000000000 and 1000000000 mm" },
        { "obstacle x beyond the coordinate bound", WithTop("\n  \"obstacles\": [ { \"x\": -1e308, \"y\": 2, \"radius\": 100 } ],"), null, null, "obstacles[0].x", "-1E+308 is out of range; it must be between -1000000000 and 1000000000 mm" },
        { "obstacle y beyond the coordinate bound", WithTop("\n  \"obstacles\": [ { \"x\": 1, \"y\": 1e308, \"radius\": 100 } ],"), null, null, "obstacles[0].y", "1E+308 is out of range; it must be between -1000000000 and 1000000000 mm" },
        { "obstacle radius beyond the coordinate bound", WithTop("\n  \"obstacles\": [ { \"x\": 1, \"y\": 2, \"radius\": 1e308 } ],"), null, null, "obstacles[0].radius", "1E+308 is out of range; it must be a positive number of mm, at most 1000000000" },
        { "start beyond the coordinate bound", WithTop("\n  \"start\": { \"x\": -1e308 },"), null, null, "start.x", "StartX = -1E+308 is out of range; it must be between -1000000000 and 1000000000 mm" },
        { "string with a lone surrogate escape", """{ "name": "m\uD800", "rows": [] }""", null, null, null, "line 1, position 11: a string contains \\uD800, half of a surrogate pair without its other half" },
        { "key with a lone surrogate escape", """{ "name": "m", "rows\uDC00": [] }""", null, null, null, "line 1, position 16: a string contains \\uDC00, half of a surrogate pair without its other half" },
        { "root not an object", "[1, 2, 3]", null, null, null, "the mission must be a JSON object" },
        { "empty file", "   \n", null, null, null, "the file is empty" },
    };

    [Theory]
    [MemberData(nameof(BadMissions))]
    public void BadMission_OneClearError_NothingMoves(string name, string content, int? row, int? action, string? field, string fragment)
    {
        using var temp = new TempFolder();
        string path = temp.Write("bad.json", content);

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, path);

        Assert.Equal(path, ex.File);
        Assert.Equal(row, ex.RowIndex);
        Assert.Equal(action, ex.ActionIndex);
        Assert.Equal(field, ex.Field);
        Assert.Contains(fragment, ex.Message, StringComparison.Ordinal);
        Assert.StartsWith($"Mission '{path}'", ex.Message, StringComparison.Ordinal);
        if (row is int r)
        {
            Assert.Contains($"row {r}", ex.Message, StringComparison.Ordinal);
        }

        if (field is not null)
        {
            Assert.Contains($"field '{field}'", ex.Message, StringComparison.Ordinal);
        }

        AssertNothingMoved(runner, outDir, name);
    }

    [Fact]
    public void BadMission_MessageNamesRowAndActionByNameAndType()
    {
        using var temp = new TempFolder();
        string path = temp.Write("bad.json", WithAction("""{ "type": "line", "srcX": 0, "srcY": 0, "dstX": 1000, "dstY": 0, "basespeed": "fast" }"""));

        (MissionException ex, _, _) = RunBad(temp, path);

        Assert.Equal("second", ex.RowName);
        Assert.Equal("line", ex.ActionType);
        Assert.Equal(
            $"Mission '{path}', row 1 'second', action 1 (line), field 'basespeed': must be a number; it is a string (\"fast\").",
            ex.Message);
    }

    [Fact]
    public void MalformedJson_LineAndPosition()
    {
        using var temp = new TempFolder();
        string path = temp.Write("bad.json", "{\n  \"name\": \"m\",\n  \"rows\": [ { \"name\": \"r\" \"actions\": [] } ]\n}\n");

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, path);

        Assert.Equal(3, ex.Line);
        Assert.Equal(27, ex.Position); // the opening quote of "actions", where a comma was expected
        Assert.Contains("line 3, position 27", ex.Message, StringComparison.Ordinal);
        Assert.Contains("malformed JSON", ex.Message, StringComparison.Ordinal);
        AssertNothingMoved(runner, outDir, "malformed");
    }

    [Fact]
    public void TrailingComma_IsMalformed()
    {
        using var temp = new TempFolder();
        string path = temp.Write("bad.json", "{ \"name\": \"m\", \"rows\": [ { \"actions\": [ { \"type\": \"wait\", \"duration\": 1 }, ] } ] }");

        (MissionException ex, _, _) = RunBad(temp, path);

        Assert.Equal(1, ex.Line);
        Assert.Contains("malformed JSON", ex.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void TooDeep_Refused()
    {
        using var temp = new TempFolder();
        string deep = new string('[', 40) + new string(']', 40);
        string path = temp.Write("bad.json", $$"""{ "name": "m", "description": "x", "rows": {{deep}} }""");

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, path);

        Assert.Contains($"nested deeper than {MissionLoader.MaxDepth} levels", ex.Message, StringComparison.Ordinal);
        Assert.Equal(1, ex.Line);
        AssertNothingMoved(runner, outDir, "too deep");
    }

    [Fact]
    public void TooLarge_Refused()
    {
        using var temp = new TempFolder();
        var sb = new StringBuilder(WithAction(GoodLine, "\n  \"description\": \""));
        sb.Insert(sb.ToString().IndexOf("\"description\": \"", StringComparison.Ordinal) + 16, new string('x', MissionLoader.MaxBytes) + "\",");
        string path = temp.Write("big.json", sb.ToString());

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, path);

        Assert.Contains("larger than the limit of 1048576 bytes (1 MiB); it was not read", ex.Message, StringComparison.Ordinal);
        AssertNothingMoved(runner, outDir, "too large");
    }

    [Fact]
    public void MissingFile_Refused()
    {
        using var temp = new TempFolder();
        string path = Path.Combine(temp.Path, "nope.json");

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, path);

        Assert.Contains("the file does not exist", ex.Message, StringComparison.Ordinal);
        AssertNothingMoved(runner, outDir, "missing");
    }

    [Fact]
    public void ByteOrderMark_Accepted()
    {
        using var temp = new TempFolder();
        string path = Path.Combine(temp.Path, "bom.json");
        File.WriteAllBytes(path, [0xEF, 0xBB, 0xBF, .. Encoding.UTF8.GetBytes(WithAction(GoodLine))]);

        Mission m = MissionLoader.LoadFile(path);

        Assert.Equal("test mission", m.Name);
        Assert.Equal(2, m.Rows.Count);
    }

    [Fact]
    public void RealismOptions_ReachTheVehicle_AndDefaultToARealisticPlant()
    {
        using var temp = new TempFolder();
        string path = temp.Write("plant.json", """
            { "name": "plant", "vehicle": { "localizationRate": 25, "localizationLatency": 60, "localizationJump": 8,
              "localizationJumpProbability": 0.2, "odometryFusionGain": 0.3, "odometryError": -0.01, "lateralSlip": 0.4,
              "steeringBacklash": 0.01 }, "rows": [ { "actions": [ { "type": "wait", "duration": 1 } ] } ] }
            """);
        SimulatedVehicleOptions v = MissionLoader.LoadFile(path).Vehicle;
        Assert.Equal((25.0, 60.0, 8.0, 0.2, 0.3, -0.01, 0.4, 0.01), (v.LocalizationRate, v.LocalizationLatency, v.LocalizationJump,
            v.LocalizationJumpProbability, v.OdometryFusionGain, v.OdometryError, v.LateralSlip, v.SteeringBacklash));

        string plain = temp.Write("plain.json", """{ "name": "plain", "rows": [ { "actions": [ { "type": "wait", "duration": 1 } ] } ] }""");
        Assert.Equal(SimulatedVehicleOptions.Default, MissionLoader.LoadFile(plain).Vehicle);
    }

    [Fact]
    public void SurrogatePairEscape_AndEscapedBackslash_Accepted()
    {
        using var temp = new TempFolder();
        string path = temp.Write("ok.json", """{ "name": "smile \uD83D\uDE00, path C:\\uD800", "rows": [ { "actions": [ { "type": "wait", "duration": 1 } ] } ] }""");

        Mission m = MissionLoader.LoadFile(path);

        Assert.Equal("smile \U0001F600, path C:\\uD800", m.Name);
    }

    [Fact]
    public void InvalidUtf8_RefusedWithLineAndPosition()
    {
        using var temp = new TempFolder();
        string path = Path.Combine(temp.Path, "latin1.json");
        File.WriteAllBytes(path, [.. "{\n  \"name\": \"Stra"u8, 0xDF, .. "e\",\n  \"rows\": []\n}\n"u8]); // "Straße" saved as Latin-1

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, path);

        Assert.Equal(2, ex.Line);
        Assert.Equal(16, ex.Position);
        Assert.Equal($"Mission '{path}', line 2, position 16: the file is not valid UTF-8 (byte 0xDF); save it as UTF-8.", ex.Message);
        AssertNothingMoved(runner, outDir, "invalid UTF-8");
    }

    [Fact]
    public void DevZero_RefusedAfterReadingOneMiB()
    {
        if (!OperatingSystem.IsLinux())
        {
            return; // /dev/zero: a file without a length that never ends
        }

        using var temp = new TempFolder();

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, "/dev/zero");

        Assert.Equal("Mission '/dev/zero': the file is larger than the limit of 1048576 bytes (1 MiB); it was not read entirely.", ex.Message);
        AssertNothingMoved(runner, outDir, "/dev/zero");
    }

    [Fact]
    public void EndlessFifo_RefusedAfterReadingOneMiB()
    {
        if (!OperatingSystem.IsLinux())
        {
            return;
        }

        using var temp = new TempFolder();
        string fifo = Path.Combine(temp.Path, "mission.fifo");
        using (var mkfifo = System.Diagnostics.Process.Start("mkfifo", [fifo]))
        {
            mkfifo.WaitForExit();
            Assert.Equal(0, mkfifo.ExitCode);
        }

        // The writer writes until the reader closes its end (then a write fails with EPIPE).
        long written = 0;
        var writer = new Thread(() =>
        {
            byte[] chunk = Encoding.ASCII.GetBytes(new string(' ', 65_536));
            try
            {
                using var stream = new FileStream(fifo, FileMode.Open, FileAccess.Write);
                while (true)
                {
                    stream.Write(chunk);
                    written += chunk.Length;
                }
            }
            catch (IOException)
            {
                // The reader has gone: what the test waits for.
            }
        })
        { IsBackground = true };
        writer.Start();

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, fifo);
        writer.Join();

        Assert.Contains("the file is larger than the limit of 1048576 bytes (1 MiB)", ex.Message, StringComparison.Ordinal);
        Assert.True(written < 4 * MissionLoader.MaxBytes, $"{written} bytes were taken from the FIFO");
        AssertNothingMoved(runner, outDir, "FIFO");
    }

    [Fact]
    public void Directory_SaysItIsADirectory()
    {
        using var temp = new TempFolder();
        string path = Directory.CreateDirectory(Path.Combine(temp.Path, "missions.json")).FullName;

        (MissionException ex, MissionRunner runner, string outDir) = RunBad(temp, path);

        Assert.Equal($"Mission '{path}': it is a directory, not a file; give the path of a mission file (JSON).", ex.Message);
        AssertNothingMoved(runner, outDir, "directory");
    }

    [Fact]
    public void CoordinatesAtTheBound_Drive()
    {
        using var temp = new TempFolder();
        string path = temp.Write("far.json", """
            {
              "name": "at the edge of the world",
              "start": { "x": -1e9, "y": 1e9 },
              "obstacles": [ { "x": 1e9, "y": -1e9, "radius": 1e9 } ],
              "rows": [ { "name": "far", "actions": [ { "type": "line", "srcX": -1e9, "srcY": 1e9, "dstX": -999998000, "dstY": 1e9, "basespeed": 600 } ] } ]
            }
            """);

        (MissionResult result, _, _) = MissionTestSupport.RunVirtual(path, temp);

        Assert.Equal(0, result.ExitCode);
    }

    [Fact]
    public void EveryRepositoryMission_Parses()
    {
        foreach (string file in Directory.GetFiles(MissionTestSupport.MissionsFolder, "*.json"))
        {
            Mission m = MissionLoader.LoadFile(file);
            Assert.NotEmpty(m.Rows);
        }
    }

    private static (MissionException Error, MissionRunner Runner, string OutDir) RunBad(TempFolder temp, string path)
    {
        string outDir = Path.Combine(temp.Path, "out");
        var writer = new StringWriter();
        var runner = new MissionRunner(new MissionRunOptions { MissionPath = path, VirtualTime = true, OutputDirectory = outDir }, writer);
        MissionException ex = Assert.Throws<MissionException>(() => runner.Run());
        Assert.Equal(string.Empty, writer.ToString());
        return (ex, runner, outDir);
    }

    private static void AssertNothingMoved(MissionRunner runner, string outDir, string name)
    {
        Assert.True(runner.DriveTasksStarted == 0, $"{name}: a DriveTask was started");
        Assert.False(Directory.Exists(outDir), $"{name}: the output folder was created");
    }
}
