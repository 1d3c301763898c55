using System.Globalization;
using System.Reflection;
using System.Text.Json;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Reads a mission file (JSON) strictly into a <see cref="Mission"/>: size limit, UTF-8, syntax with
/// line and position, nesting depth, strings that are valid Unicode, then every object with its known keys, types and ranges. The first
/// problem found is thrown as one <see cref="MissionException"/>.
/// </summary>
/// <remarks>
/// What the movements check themselves (a line's speed limits, a wait's duration range, …) is
/// checked by constructing them, in <see cref="MissionExecutor.Validate"/>, still before anything moves.
/// </remarks>
internal static class MissionLoader
{
    /// <summary>The largest mission file accepted, bytes.</summary>
    public const int MaxBytes = StrictJson.MaxBytes;

    /// <summary>The deepest nesting of objects and arrays accepted (the format itself needs 6).</summary>
    public const int MaxDepth = StrictJson.MaxDepth;

    /// <summary>
    /// The largest absolute coordinate accepted, mm (1000 km): for line ends and obstacle centres, and
    /// as the largest obstacle radius; the same bound <see cref="SimulatedVehicleOptions"/> puts on the
    /// start pose. Within it every difference, length and distance the control loop computes is finite
    /// and still resolves far below a millimetre; a bare "finite" would let ±1e308 through, whose
    /// difference overflows to infinity on the first tick.
    /// </summary>
    public const double MaxCoordinate = 1e9;

    /// <summary>The name the embedded default mission goes by in messages.</summary>
    public const string DefaultMissionName = "(embedded) warehouse-loop.json";

    /// <summary>The embedded default mission's resource name.</summary>
    private const string DefaultResource = "Clumsy.Sim.Missions.warehouse-loop.json";

    /// <summary>The default for <see cref="Mission.TimeLimitMs"/>: 10 minutes.</summary>
    private const double DefaultTimeLimitMs = 600_000;

    private static readonly string[] s_missionKeys = ["name", "description", "start", "vehicle", "obstacles", "timeLimit", "rows"];
    private static readonly string[] s_startKeys = ["x", "y", "heading"];
    private static readonly string[] s_obstacleKeys = ["name", "x", "y", "radius", "appearAt", "disappearAt"];
    private static readonly string[] s_rowKeys = ["name", "actions"];
    private static readonly string[] s_lineKeys =
        ["type", "name", "until", "srcX", "srcY", "dstX", "dstY", "basespeed", "acceleration", "deceleration", "lookahead", "maxSteer", "goalTolerance", "creepSpeed", "wheelbase", "onObstacle"];

    private static readonly string[] s_steerKeys = ["type", "name", "until", "angle", "tolerance", "timeout"];
    private static readonly string[] s_waitKeys = ["type", "name", "until", "duration"];
    private static readonly string[] s_waitClearKeys = ["type", "name", "until", "distClear", "holdTime", "staleAfter", "timeout"];
    private static readonly string[] s_waitClearInnerKeys = ["distClear", "holdTime", "staleAfter", "timeout"];
    private static readonly string[] s_stallKeys = ["type", "name", "until", "speed", "after", "duration"];
    private static readonly string[] s_failKeys = ["type", "name", "until", "message", "speed", "after"];
    private static readonly string[] s_onObstacleKeys = ["waitClear", "resume", "maxStops"];
    /// <summary>The protective field's defaults.</summary>
    private static readonly ProtectiveFieldCheck s_field = new();

    private static readonly string[] s_obstacleConditionKeys = ["type", "distThres", "staleAfter", "fail", "margin", "deceleration"];
    private static readonly string[] s_timeoutConditionKeys = ["type", "ms", "fail"];
    private static readonly string[] s_pathKeys = ["type", "name", "until", "segments", "basespeed", "acceleration", "deceleration", "lateralAcceleration", "lookahead", "maxSteer", "goalTolerance", "creepSpeed"];
    private static readonly string[] s_segmentTypes = ["line", "arc", "nurbs"];
    private static readonly string[] s_lineSegmentKeys = ["type", "x0", "y0", "x1", "y1"];
    private static readonly string[] s_arcSegmentKeys = ["type", "cx", "cy", "radius", "startAngle", "endAngle", "x0", "y0", "x1", "y1", "turn"];
    private static readonly string[] s_nurbsSegmentKeys = ["type", "degree", "controlPoints", "knots"];
    private static readonly string[] s_controlPointKeys = ["x", "y", "weight"];
    private static readonly string[] s_actionTypes = ["line", "path", "steer", "wait", "waitClear", "stall", "fail"];
    private static readonly string[] s_conditionTypes = ["obstacle", "timeout"];

    /// <summary>The vehicle options a mission may set: JSON key, property name, setter.</summary>
    private static readonly (string Key, string Property, Func<SimulatedVehicleOptions, double, SimulatedVehicleOptions> Set)[] s_vehicleFields =
    [
        ("wheelbase", nameof(SimulatedVehicleOptions.Wheelbase), (o, v) => o with { Wheelbase = v }),
        ("width", nameof(SimulatedVehicleOptions.Width), (o, v) => o with { Width = v }),
        ("frontOverhang", nameof(SimulatedVehicleOptions.FrontOverhang), (o, v) => o with { FrontOverhang = v }),
        ("rearOverhang", nameof(SimulatedVehicleOptions.RearOverhang), (o, v) => o with { RearOverhang = v }),
        ("maxSpeed", nameof(SimulatedVehicleOptions.MaxSpeed), (o, v) => o with { MaxSpeed = v }),
        ("maxAcceleration", nameof(SimulatedVehicleOptions.MaxAcceleration), (o, v) => o with { MaxAcceleration = v }),
        ("maxDeceleration", nameof(SimulatedVehicleOptions.MaxDeceleration), (o, v) => o with { MaxDeceleration = v }),
        ("maxSteeringAngle", nameof(SimulatedVehicleOptions.MaxSteeringAngle), (o, v) => o with { MaxSteeringAngle = v }),
        ("maxSteeringRate", nameof(SimulatedVehicleOptions.MaxSteeringRate), (o, v) => o with { MaxSteeringRate = v }),
        ("speedLag", nameof(SimulatedVehicleOptions.SpeedLag), (o, v) => o with { SpeedLag = v }),
        ("standstillSpeed", nameof(SimulatedVehicleOptions.StandstillSpeed), (o, v) => o with { StandstillSpeed = v }),
        ("steeringLag", nameof(SimulatedVehicleOptions.SteeringLag), (o, v) => o with { SteeringLag = v }),
        ("poseNoise", nameof(SimulatedVehicleOptions.PoseNoise), (o, v) => o with { PoseNoise = v }),
        ("headingNoise", nameof(SimulatedVehicleOptions.HeadingNoise), (o, v) => o with { HeadingNoise = v }),
        ("obstacleSensorRange", nameof(SimulatedVehicleOptions.ObstacleSensorRange), (o, v) => o with { ObstacleSensorRange = v }),
        ("obstacleSensorNoise", nameof(SimulatedVehicleOptions.ObstacleSensorNoise), (o, v) => o with { ObstacleSensorNoise = v }),
        ("physicsStep", nameof(SimulatedVehicleOptions.PhysicsStep), (o, v) => o with { PhysicsStep = v }),
        ("localizationRate", nameof(SimulatedVehicleOptions.LocalizationRate), (o, v) => o with { LocalizationRate = v }),
        ("localizationLatency", nameof(SimulatedVehicleOptions.LocalizationLatency), (o, v) => o with { LocalizationLatency = v }),
        ("localizationJumpProbability", nameof(SimulatedVehicleOptions.LocalizationJumpProbability), (o, v) => o with { LocalizationJumpProbability = v }),
        ("localizationJump", nameof(SimulatedVehicleOptions.LocalizationJump), (o, v) => o with { LocalizationJump = v }),
        ("odometryFusionGain", nameof(SimulatedVehicleOptions.OdometryFusionGain), (o, v) => o with { OdometryFusionGain = v }),
        ("odometryError", nameof(SimulatedVehicleOptions.OdometryError), (o, v) => o with { OdometryError = v }),
        ("lateralSlip", nameof(SimulatedVehicleOptions.LateralSlip), (o, v) => o with { LateralSlip = v }),
        ("steeringBacklash", nameof(SimulatedVehicleOptions.SteeringBacklash), (o, v) => o with { SteeringBacklash = v }),
    ];

    /// <summary>The JSON keys of the vehicle object: the options above and the seed.</summary>
    private static readonly string[] s_vehicleKeys = [.. s_vehicleFields.Select(f => f.Key), "seed"];

    /// <summary>Reads and checks the mission file at <paramref name="path"/>.</summary>
    /// <param name="path">The file.</param>
    /// <returns>The mission.</returns>
    /// <exception cref="MissionException">The file is missing, a directory, unreadable, too large or wrong.</exception>
    public static Mission LoadFile(string path)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(path);
        byte[] bytes;
        try
        {
            bytes = StrictJson.ReadFile(path, "a mission file");
        }
        catch (StrictJsonException ex)
        {
            throw Refused(path, ex);
        }

        return Parse(path, bytes);
    }

    /// <summary>Reads the embedded default mission.</summary>
    /// <returns>The mission.</returns>
    public static Mission LoadDefault() => Parse(DefaultMissionName, DefaultMissionBytes());

    /// <summary>The embedded default mission's bytes.</summary>
    /// <returns>The file's content.</returns>
    public static byte[] DefaultMissionBytes()
    {
        using Stream stream = Assembly.GetExecutingAssembly().GetManifestResourceStream(DefaultResource)
            ?? throw new InvalidOperationException($"The embedded default mission '{DefaultResource}' is missing from the assembly.");
        using var copy = new MemoryStream();
        stream.CopyTo(copy);
        return copy.ToArray();
    }

    /// <summary>Parses and checks a mission from its bytes.</summary>
    /// <param name="file">The file's name, for errors.</param>
    /// <param name="bytes">The content (UTF-8; a byte order mark is allowed).</param>
    /// <returns>The mission.</returns>
    /// <exception cref="MissionException">The content is too large or wrong.</exception>
    public static Mission Parse(string file, ReadOnlyMemory<byte> bytes)
    {
        JsonDocument doc;
        try
        {
            doc = StrictJson.Parse(bytes, "file", "a JSON object with at least 'name' and 'rows'");
        }
        catch (StrictJsonException ex)
        {
            throw Refused(file, ex);
        }

        using (doc)
        {
            return ReadMission(file, doc.RootElement);
        }
    }

    /// <summary>The strict JSON layer's refusal as a mission error, at its line and position.</summary>
    private static MissionException Refused(string file, StrictJsonException ex) =>
        new(file, new MissionLocation(Line: ex.Line, Position: ex.Position), ex.Describe(inlineLocation: false), ex.InnerException ?? ex);

    private static Mission ReadMission(string file, JsonElement root)
    {
        var r = new JsonObjectReader(file, MissionLocation.File, root, "the mission", s_missionKeys);
        string name = r.String("name");
        string? description = r.OptionalString("description");
        SimulatedVehicleOptions vehicle = ReadVehicle(file, r);
        double timeLimit = r.OptionalNumber("timeLimit", 1000, 86_400_000, "ms") ?? DefaultTimeLimitMs;
        IReadOnlyList<ObstacleSpec> obstacles = ReadObstacles(file, r);
        IReadOnlyList<JsonElement> rowElements = r.NonEmptyArray("rows", "rows");
        var rows = new List<RowSpec>(rowElements.Count);
        for (int i = 0; i < rowElements.Count; i++)
        {
            rows.Add(ReadRow(file, i, rowElements[i]));
        }

        return new Mission(file, name, description, vehicle, obstacles, timeLimit, rows);
    }

    private static SimulatedVehicleOptions ReadVehicle(string file, JsonObjectReader mission)
    {
        var o = new SimulatedVehicleOptions();
        if (mission.OptionalElement("start") is JsonElement startElement)
        {
            var s = new JsonObjectReader(file, MissionLocation.File.Child("start"), startElement, "the start pose", s_startKeys);
            o = o with
            {
                StartX = s.OptionalNumber("x") ?? 0,
                StartY = s.OptionalNumber("y") ?? 0,
                StartHeading = s.OptionalNumber("heading") ?? 0,
            };
        }

        if (mission.OptionalElement("vehicle") is JsonElement vehicleElement)
        {
            var v = new JsonObjectReader(file, MissionLocation.File.Child("vehicle"), vehicleElement, "the vehicle", s_vehicleKeys);
            foreach ((string key, _, Func<SimulatedVehicleOptions, double, SimulatedVehicleOptions> set) in s_vehicleFields)
            {
                if (v.OptionalNumber(key) is double value)
                {
                    o = set(o, value);
                }
            }

            if (v.OptionalInteger("seed", int.MinValue, int.MaxValue) is int seed)
            {
                o = o with { Seed = seed };
            }
        }

        // The vehicle's own checks, reported against the field they concern.
        if (o.Problems() is [ParameterRangeError problem, ..])
        {
            string field = problem.Parameter switch
            {
                nameof(SimulatedVehicleOptions.StartX) => "start.x",
                nameof(SimulatedVehicleOptions.StartY) => "start.y",
                nameof(SimulatedVehicleOptions.StartHeading) => "start.heading",
                string property => "vehicle." + (s_vehicleFields.FirstOrDefault(f => f.Property == property).Key ?? property),
                null => "vehicle",
            };
            throw new MissionException(file, MissionLocation.File.WithField(field), problem.Problem);
        }

        return o;
    }

    private static List<ObstacleSpec> ReadObstacles(string file, JsonObjectReader mission)
    {
        IReadOnlyList<JsonElement>? items = mission.OptionalArray("obstacles");
        if (items is null)
        {
            return [];
        }

        var list = new List<ObstacleSpec>(items.Count);
        for (int i = 0; i < items.Count; i++)
        {
            MissionLocation where = MissionLocation.File.Child("obstacles").Child(string.Create(CultureInfo.InvariantCulture, $"[{i}]"));
            var r = new JsonObjectReader(file, where, items[i], "an obstacle", s_obstacleKeys);
            string name = r.OptionalString("name") ?? string.Create(CultureInfo.InvariantCulture, $"obstacle {i}");
            double x = Coordinate(r, "x");
            double y = Coordinate(r, "y");
            double radius = r.Number("radius");
            if (!(radius > 0 && radius <= MaxCoordinate))
            {
                throw r.FieldError("radius", Invariant($"{radius} is out of range; it must be a positive number of mm, at most {MaxCoordinate}"));
            }

            double appear = r.OptionalNumber("appearAt", 0, 86_400_000, "ms") ?? 0;
            double? disappear = r.OptionalNumber("disappearAt", 0, 86_400_000, "ms");
            if (disappear is double d && d <= appear)
            {
                throw r.FieldError("disappearAt", string.Create(CultureInfo.InvariantCulture, $"{d} ms is not after appearAt ({appear} ms)"));
            }

            list.Add(new ObstacleSpec(new Obstacle(name, x, y, radius), appear, disappear));
        }

        return list;
    }

    private static RowSpec ReadRow(string file, int index, JsonElement element)
    {
        // The row's name first, so that every later error can name the row.
        string? name = element.ValueKind == JsonValueKind.Object
            && element.TryGetProperty("name", out JsonElement n)
            && n.ValueKind == JsonValueKind.String
            && !string.IsNullOrWhiteSpace(n.GetString())
                ? n.GetString()
                : null;
        var where = new MissionLocation(RowIndex: index, RowName: name);
        var r = new JsonObjectReader(file, where, element, "a row", s_rowKeys);
        name = r.OptionalString("name") ?? string.Create(CultureInfo.InvariantCulture, $"row {index}");
        IReadOnlyList<JsonElement> actionElements = r.NonEmptyArray("actions", "actions");
        var actions = new List<ActionSpec>(actionElements.Count);
        for (int i = 0; i < actionElements.Count; i++)
        {
            actions.Add(ReadAction(file, where with { RowName = name, ActionIndex = i }, actionElements[i]));
        }

        return new RowSpec(index, name, actions);
    }

    private static ActionSpec ReadAction(string file, MissionLocation where, JsonElement element)
    {
        int index = where.ActionIndex!.Value;
        if (element.ValueKind != JsonValueKind.Object)
        {
            throw new MissionException(file, where, $"an action must be a JSON object; it is {JsonObjectReader.Describe(element)}");
        }

        if (!element.TryGetProperty("type", out JsonElement t))
        {
            throw new MissionException(file, where.WithField("type"), $"required field is missing (one of: {string.Join(", ", s_actionTypes)})");
        }

        if (t.ValueKind != JsonValueKind.String)
        {
            throw new MissionException(file, where.WithField("type"), $"must be a string (one of: {string.Join(", ", s_actionTypes)}); it is {JsonObjectReader.Describe(t)}");
        }

        string type = t.GetString()!;
        where = where with { ActionType = type };
        string[] keys = type switch
        {
            "line" => s_lineKeys,
            "path" => s_pathKeys,
            "steer" => s_steerKeys,
            "wait" => s_waitKeys,
            "waitClear" => s_waitClearKeys,
            "stall" => s_stallKeys,
            "fail" => s_failKeys,
            _ => throw new MissionException(file, where.WithField("type"), $"unknown action type '{type}' (known types: {string.Join(", ", s_actionTypes)})"),
        };

        var r = new JsonObjectReader(file, where, element, $"a {type} action", keys);
        string? name = r.OptionalString("name");
        IReadOnlyList<ConditionSpec> until = ReadConditions(file, r);
        switch (type)
        {
            case "line":
                LineAction line = ReadLine(file, r, index, name, until);
                return line with { Until = WithProtectiveField(line.Until) };
            case "path":
                PathAction path = ReadPath(file, r, index, name, until);
                return path with { Until = WithProtectiveField(path.Until) };
            case "steer":
                double angle = r.Number("angle");
                return new SteerAction(index, name ?? Invariant($"steer to {angle:0.###} rad"), until, angle, r.OptionalNumber("tolerance"), r.OptionalNumber("timeout"));
            case "wait":
                double duration = r.Number("duration");
                return new WaitAction(index, name ?? Invariant($"wait {duration:0} ms"), until, duration);
            case "waitClear":
                return ReadWaitClear(r, index, name, until);
            case "stall":
                double stallFor = r.Number("duration");
                return new StallAction(index, name ?? Invariant($"stall {stallFor:0} ms"), until, r.OptionalNumber("speed") ?? 500, r.OptionalNumber("after") ?? 1000, stallFor);
            default:
                string message = r.String("message");
                return new FailAction(index, name ?? "fail", until, message, r.OptionalNumber("speed") ?? 0, r.OptionalNumber("after") ?? 0);
        }
    }

    private static LineAction ReadLine(string file, JsonObjectReader r, int index, string? name, IReadOnlyList<ConditionSpec> until)
    {
        double sx = Coordinate(r, "srcX");
        double sy = Coordinate(r, "srcY");
        double dx = Coordinate(r, "dstX");
        double dy = Coordinate(r, "dstY");
        double speed = r.Number("basespeed");
        ObstacleRecovery? recovery = null;
        if (r.OptionalElement("onObstacle") is JsonElement onObstacle)
        {
            var o = new JsonObjectReader(file, r.Where.Child("onObstacle"), onObstacle, "onObstacle", s_onObstacleKeys);
            JsonElement waitElement = o.OptionalElement("waitClear")
                ?? throw o.FieldError("waitClear", "required field is missing (an object with distClear and optionally holdTime, staleAfter, timeout)");
            var w = new JsonObjectReader(file, o.Where.Child("waitClear"), waitElement, "onObstacle.waitClear", s_waitClearInnerKeys);
            WaitClearAction wait = ReadWaitClear(w, index, "wait for clearance", []);
            bool resume = o.OptionalBool("resume") ?? true;
            int maxStops = o.OptionalInteger("maxStops", 1, 100) ?? 10;
            ConditionSpec? obstacle = until.FirstOrDefault(c => c is ObstacleCondition);
            if (obstacle is not ObstacleCondition oc)
            {
                throw r.FieldError("onObstacle", "there is no obstacle condition in 'until' for it to handle; add { \"type\": \"obstacle\", \"distThres\": … }");
            }

            if (oc.Fail)
            {
                throw r.FieldError("onObstacle", Invariant($"until[{oc.Index}] has \"fail\": true, which fails the action instead; give one or the other"));
            }

            if (oc.DistThres is double distThres && wait.DistClear < distThres)
            {
                throw o.FieldError("waitClear", Invariant($"distClear ({wait.DistClear} mm) is less than the obstacle condition's distThres ({distThres} mm): the vehicle would stop again at once"));
            }

            double fieldAtRest = oc.Margin ?? s_field.margin;
            if (oc.DistThres is null && wait.DistClear <= fieldAtRest)
            {
                throw o.FieldError("waitClear", Invariant($"distClear ({wait.DistClear} mm) is not more than the protective field at standstill (its margin, {fieldAtRest} mm): the vehicle would stop again at once"));
            }

            recovery = new ObstacleRecovery(wait, resume, maxStops);
        }

        return new LineAction(
            index,
            name ?? Invariant($"line ({sx:0}, {sy:0}) → ({dx:0}, {dy:0})"),
            until,
            sx,
            sy,
            dx,
            dy,
            speed,
            r.OptionalNumber("acceleration"),
            r.OptionalNumber("deceleration"),
            r.OptionalNumber("lookahead"),
            r.OptionalNumber("maxSteer"),
            r.OptionalNumber("goalTolerance"),
            r.OptionalNumber("creepSpeed"),
            r.OptionalNumber("wheelbase"),
            recovery);
    }

    private static PathAction ReadPath(string file, JsonObjectReader r, int index, string? name, IReadOnlyList<ConditionSpec> until)
    {
        IReadOnlyList<JsonElement> items = r.NonEmptyArray("segments", "segments (line, arc, nurbs)");
        var segments = new List<PathSegment>(items.Count);
        for (int i = 0; i < items.Count; i++)
        {
            segments.Add(ReadSegment(file, r.Where.Child(Invariant($"segments[{i}]")), items[i]));
        }

        AgvPath path;
        try
        {
            path = new AgvPath(segments);
        }
        catch (ArgumentException ex) when (ParameterRange.TryGet(ex, out ParameterRangeError? error))
        {
            throw r.Error(r.Where.Child("segments"), error.Problem, ex);
        }

        return new PathAction(
            index,
            name ?? Invariant($"path of {segments.Count} segment(s), {path.Length:0} mm"),
            until,
            path,
            r.Number("basespeed"),
            r.OptionalNumber("acceleration"),
            r.OptionalNumber("deceleration"),
            r.OptionalNumber("lateralAcceleration"),
            r.OptionalNumber("lookahead"),
            r.OptionalNumber("maxSteer"),
            r.OptionalNumber("goalTolerance"),
            r.OptionalNumber("creepSpeed"));
    }

    /// <summary>One segment of a path action: a line, an arc (by centre and angles, or by its ends and a radius) or a NURBS curve.</summary>
    private static PathSegment ReadSegment(string file, MissionLocation where, JsonElement element)
    {
        if (element.ValueKind != JsonValueKind.Object)
        {
            throw new MissionException(file, where, $"a segment must be a JSON object; it is {JsonObjectReader.Describe(element)}");
        }

        string type = element.TryGetProperty("type", out JsonElement t) && t.ValueKind == JsonValueKind.String
            ? t.GetString()!
            : throw new MissionException(file, where.Child("type"), $"required string field (one of: {string.Join(", ", s_segmentTypes)})");
        string[] keys = type switch
        {
            "line" => s_lineSegmentKeys,
            "arc" => s_arcSegmentKeys,
            "nurbs" => s_nurbsSegmentKeys,
            _ => throw new MissionException(file, where.Child("type"), $"unknown segment type '{type}' (known types: {string.Join(", ", s_segmentTypes)})"),
        };
        var r = new JsonObjectReader(file, where, element, $"a {type} segment", keys);
        try
        {
            switch (type)
            {
                case "line":
                    return PathSegment.Line(Coordinate(r, "x0"), Coordinate(r, "y0"), Coordinate(r, "x1"), Coordinate(r, "y1"));
                case "arc" when r.OptionalElement("cx") is not null:
                    return PathSegment.Arc(Coordinate(r, "cx"), Coordinate(r, "cy"), r.Number("radius"), r.Number("startAngle"), r.Number("endAngle"));
                case "arc":
                    string turn = r.OptionalString("turn") ?? throw r.FieldError("turn", "required (\"left\" or \"right\") for an arc given by its ends; or give cx, cy, radius, startAngle, endAngle");
                    if (turn is not ("left" or "right"))
                    {
                        throw r.FieldError("turn", $"must be \"left\" or \"right\"; it is '{turn}'");
                    }

                    return PathSegment.ArcThrough(Coordinate(r, "x0"), Coordinate(r, "y0"), Coordinate(r, "x1"), Coordinate(r, "y1"), r.Number("radius"), turn == "left");
                default:
                    IReadOnlyList<JsonElement> points = r.NonEmptyArray("controlPoints", "control points {x, y, weight}");
                    var control = new List<(double X, double Y, double Weight)>(points.Count);
                    for (int i = 0; i < points.Count; i++)
                    {
                        var p = new JsonObjectReader(file, where.Child(Invariant($"controlPoints[{i}]")), points[i], "a control point", s_controlPointKeys);
                        control.Add((Coordinate(p, "x"), Coordinate(p, "y"), p.OptionalNumber("weight") ?? 1));
                    }

                    IReadOnlyList<JsonElement> knotElements = r.NonEmptyArray("knots", "knot values");
                    var knots = new List<double>(knotElements.Count);
                    foreach (JsonElement k in knotElements)
                    {
                        knots.Add(k.ValueKind == JsonValueKind.Number ? k.GetDouble() : throw r.FieldError("knots", $"knots must be numbers; one is {JsonObjectReader.Describe(k)}"));
                    }

                    return PathSegment.Nurbs((int)r.Number("degree", 1, 3, "(degree)"), control, knots);
            }
        }
        catch (ArgumentException ex) when (ParameterRange.TryGet(ex, out ParameterRangeError? error))
        {
            throw new MissionException(file, where, error.Problem, ex);
        }
    }

    private static WaitClearAction ReadWaitClear(JsonObjectReader r, int index, string? name, IReadOnlyList<ConditionSpec> until)
    {
        double distClear = r.Number("distClear");
        return new WaitClearAction(
            index,
            name ?? Invariant($"wait until clear > {distClear:0} mm"),
            until,
            distClear,
            r.OptionalNumber("holdTime"),
            r.OptionalNumber("staleAfter"),
            r.OptionalNumber("timeout"));
    }

    private static List<ConditionSpec> ReadConditions(string file, JsonObjectReader action)
    {
        IReadOnlyList<JsonElement>? items = action.OptionalArray("until");
        if (items is null)
        {
            return [];
        }

        var list = new List<ConditionSpec>(items.Count);
        for (int i = 0; i < items.Count; i++)
        {
            MissionLocation where = action.Where.Child("until").Child(Invariant($"[{i}]"));
            JsonElement e = items[i];
            string? type = e.ValueKind == JsonValueKind.Object && e.TryGetProperty("type", out JsonElement t) && t.ValueKind == JsonValueKind.String ? t.GetString() : null;
            string[] keys = type switch
            {
                "obstacle" => s_obstacleConditionKeys,
                "timeout" => s_timeoutConditionKeys,
                null when e.ValueKind != JsonValueKind.Object => throw new MissionException(file, where, $"a condition must be a JSON object; it is {JsonObjectReader.Describe(e)}"),
                null => throw new MissionException(file, where.Child("type"), $"required field is missing or not a string (one of: {string.Join(", ", s_conditionTypes)})"),
                _ => throw new MissionException(file, where.Child("type"), $"unknown condition type '{type}' (known types: {string.Join(", ", s_conditionTypes)})"),
            };
            var r = new JsonObjectReader(file, where, e, $"a {type} condition", keys);
            bool fail = r.OptionalBool("fail") ?? false;
            list.Add(type == "obstacle"
                ? ReadObstacleCondition(r, i, fail)
                : new TimeoutCondition(i, fail, r.OptionalNumber("ms", 1, 86_400_000, "ms") ?? throw r.FieldError("ms", "required field is missing (it must be a number of ms)")));
        }

        return list;
    }

    /// <summary>
    /// An obstacle condition: with <c>distThres</c> the seed's fixed threshold; without it the
    /// protective field, which alone takes <c>margin</c> and <c>deceleration</c>.
    /// </summary>
    private static ObstacleCondition ReadObstacleCondition(JsonObjectReader r, int index, bool fail)
    {
        double? distThres = r.OptionalNumber("distThres");
        double? margin = r.OptionalNumber("margin");
        double? deceleration = r.OptionalNumber("deceleration");
        if (distThres is not null && (margin is not null || deceleration is not null))
        {
            throw r.FieldError(
                margin is not null ? "margin" : "deceleration",
                "belongs to the protective field, which is used when there is no distThres; give distThres (a fixed threshold) or the field's margin and deceleration, not both");
        }

        return new ObstacleCondition(index, fail, distThres, r.OptionalNumber("staleAfter"), margin, deceleration);
    }

    /// <summary>
    /// A line or path action with no obstacle condition gets the protective field, failing the action
    /// when it fires: a built-in movement never drives blind. An action that names one keeps its own.
    /// </summary>
    private static IReadOnlyList<ConditionSpec> WithProtectiveField(IReadOnlyList<ConditionSpec> until) =>
        until.Any(c => c is ObstacleCondition)
            ? until
            : [.. until, new ObstacleCondition(until.Count, Fail: true, DistThres: null, StaleAfter: null, Implicit: true)];

    /// <summary>A required coordinate, mm, within ±<see cref="MaxCoordinate"/>.</summary>
    private static double Coordinate(JsonObjectReader r, string name) => r.Number(name, -MaxCoordinate, MaxCoordinate, "mm");

    private static string Invariant(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);
}
