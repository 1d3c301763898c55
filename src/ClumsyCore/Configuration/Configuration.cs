using System.Globalization;
using System.Text;
using System.Text.Json;

namespace ClumsyCore;

/// <summary>
/// The tunable settings of ClumsyCore: the DriveTask tick period, the watchdog timeout and the basic speed.
/// </summary>
/// <remarks>
/// <para>
/// A <see cref="Configuration"/> object is immutable. The configuration in force is <see cref="conf"/>; it starts
/// as <see cref="Default"/>, the values embedded in the assembly (resource <c>ClumsyCore.res.defaultconf.json</c>),
/// and is replaced as a whole by <see cref="FromFile(string)"/>.
/// </para>
/// <para>
/// Thread safety: <see cref="conf"/> may be read from any thread at any time; it is replaced by an atomic (volatile)
/// reference swap, so a reader sees either the old or the new configuration, never a mixture.
/// <see cref="FromFile(string)"/> may be called from any thread; when several calls race, the last one to finish
/// wins. Because configuration objects are immutable, a running DriveTask keeps the interval (and the other values)
/// of the configuration it started with; a new configuration takes effect for DriveTasks started afterwards.
/// </para>
/// <para>
/// A file passed to <see cref="FromFile(string)"/> is a JSON object whose keys override the embedded defaults
/// (not the configuration currently in force). Key names are case-sensitive. For example:
/// </para>
/// <code>
/// { "DriveTaskInterval": 10, "DriveTaskTimeout": 200, "basicSpeed": 450.5 }
/// </code>
/// </remarks>
public sealed class Configuration
{
    /// <summary>The manifest resource name of the embedded defaults.</summary>
    internal const string DefaultResourceName = "ClumsyCore.res.defaultconf.json";

    internal const int MinDriveTaskInterval = 1;
    internal const int MaxDriveTaskInterval = 1000;
    internal const int MinDriveTaskTimeout = MinDriveTaskInterval + 1;
    internal const int MaxDriveTaskTimeout = 60000;
    internal const double MaxBasicSpeed = 10000;

    private const string IntervalKey = nameof(DriveTaskInterval);
    private const string TimeoutKey = nameof(DriveTaskTimeout);
    private const string SpeedKey = nameof(basicSpeed);

    private const string IntervalRange = "allowed 1–1000 ms (integer)";
    private const string TimeoutRange = "allowed 2–60000 ms (integer) and greater than DriveTaskInterval";
    private const string SpeedRange = "allowed greater than 0 and at most 10000 mm/s";

    private static readonly string[] s_knownKeys = [IntervalKey, TimeoutKey, SpeedKey];

    // Field initializers run in textual order: s_default must be loaded before s_conf copies it.
    private static readonly Configuration s_default = LoadDefault();
    private static volatile Configuration s_conf = s_default;

    private readonly int _driveTaskInterval;
    private readonly int _driveTaskTimeout;
    private readonly double _basicSpeed;

    /// <summary>
    /// Initializes a new configuration with the values of <see cref="Default"/>; set properties in an object
    /// initializer to change some of them.
    /// </summary>
    /// <remarks>
    /// Each property setter checks its own range. The rule that <see cref="DriveTaskTimeout"/> must be greater than
    /// <see cref="DriveTaskInterval"/> involves two properties and is checked when the configuration is put in force.
    /// </remarks>
    public Configuration()
        : this(s_default._driveTaskInterval, s_default._driveTaskTimeout, s_default._basicSpeed)
    {
    }

    private Configuration(int driveTaskInterval, int driveTaskTimeout, double basicSpeed)
    {
        _driveTaskInterval = driveTaskInterval;
        _driveTaskTimeout = driveTaskTimeout;
        _basicSpeed = basicSpeed;
    }

    /// <summary>
    /// Gets the configuration in force.
    /// </summary>
    /// <value>
    /// Initially <see cref="Default"/>; replaced by <see cref="FromFile(string)"/>. Never <see langword="null"/>.
    /// </value>
    /// <remarks>
    /// Safe to read from any thread. The reference is swapped atomically, so read it once and use that object if
    /// several values must be consistent with each other.
    /// </remarks>
    public static Configuration conf => s_conf;

    /// <summary>
    /// Gets the defaults embedded in the assembly (resource <c>ClumsyCore.res.defaultconf.json</c>):
    /// <see cref="DriveTaskInterval"/> 20 ms, <see cref="DriveTaskTimeout"/> 300 ms, <see cref="basicSpeed"/> 600 mm/s.
    /// </summary>
    /// <remarks>Loaded once, when the <see cref="Configuration"/> type is first used. Safe to read from any thread.</remarks>
    public static Configuration Default => s_default;

    /// <summary>
    /// Gets the DriveTask tick period, in milliseconds.
    /// </summary>
    /// <value>
    /// Range: 1 to 1000 ms (integer). Default: 20 ms.
    /// </value>
    /// <exception cref="ArgumentOutOfRangeException">(init) The value is outside 1–1000.</exception>
    public int DriveTaskInterval
    {
        get => _driveTaskInterval;
        init
        {
            if (!IsValidInterval(value))
            {
                throw new ArgumentOutOfRangeException(
                    nameof(value), value, Invariant($"{IntervalKey}: {value} is out of range; {IntervalRange}."));
            }

            _driveTaskInterval = value;
        }
    }

    /// <summary>
    /// Gets the watchdog timeout, in milliseconds: if the DriveTask has not ticked for this long, the vehicle is stopped.
    /// </summary>
    /// <value>
    /// Range: an integer greater than <see cref="DriveTaskInterval"/> and at most 60000 ms (so 2 to 60000 ms).
    /// Default: 300 ms.
    /// </value>
    /// <exception cref="ArgumentOutOfRangeException">(init) The value is outside 2–60000.</exception>
    public int DriveTaskTimeout
    {
        get => _driveTaskTimeout;
        init
        {
            if (!IsValidTimeout(value))
            {
                throw new ArgumentOutOfRangeException(
                    nameof(value), value, Invariant($"{TimeoutKey}: {value} is out of range; {TimeoutRange}."));
            }

            _driveTaskTimeout = value;
        }
    }

    /// <summary>
    /// Gets the basic (cruising) speed of the vehicle, in millimetres per second.
    /// </summary>
    /// <value>
    /// Range: finite, greater than 0 and at most 10000 mm/s. Default: 600 mm/s.
    /// </value>
    /// <exception cref="ArgumentOutOfRangeException">(init) The value is not finite, not positive, or above 10000.</exception>
    public double basicSpeed
    {
        get => _basicSpeed;
        init
        {
            if (!IsValidSpeed(value))
            {
                throw new ArgumentOutOfRangeException(
                    nameof(value), value, Invariant($"{SpeedKey}: {value} is out of range; {SpeedRange}."));
            }

            _basicSpeed = value;
        }
    }

    /// <summary>
    /// Gets <see cref="DriveTaskInterval"/> as a <see cref="TimeSpan"/>.
    /// </summary>
    /// <value>Range: 1 to 1000 ms. Default: 20 ms.</value>
    public TimeSpan DriveTaskIntervalSpan => TimeSpan.FromMilliseconds(_driveTaskInterval);

    /// <summary>
    /// Gets <see cref="DriveTaskTimeout"/> as a <see cref="TimeSpan"/>.
    /// </summary>
    /// <value>Range: 2 to 60000 ms, greater than <see cref="DriveTaskIntervalSpan"/>. Default: 300 ms.</value>
    public TimeSpan DriveTaskTimeoutSpan => TimeSpan.FromMilliseconds(_driveTaskTimeout);

    /// <summary>
    /// Reads a JSON configuration file, validates it and, if it is valid, puts it in force as <see cref="conf"/>.
    /// </summary>
    /// <param name="path">The path of the file: a JSON object of at most 1 MiB.</param>
    /// <returns>The new configuration, which is now <see cref="conf"/>.</returns>
    /// <remarks>
    /// <para>
    /// Keys present in the file override the embedded defaults (<see cref="Default"/>), not the configuration
    /// currently in force; keys absent from the file take their default values. Known keys (case-sensitive):
    /// <c>DriveTaskInterval</c>, <c>DriveTaskTimeout</c>, <c>basicSpeed</c>. Unknown or duplicate keys, values of
    /// the wrong type and values out of range are refused; the rule "<c>DriveTaskTimeout</c> greater than
    /// <c>DriveTaskInterval</c>" is checked on the merged values.
    /// </para>
    /// <para>
    /// May be called from any thread. If the file is refused, <see cref="conf"/> is unchanged. DriveTasks already
    /// running keep the configuration they started with.
    /// </para>
    /// </remarks>
    /// <exception cref="ArgumentException"><paramref name="path"/> is <see langword="null"/>, empty or white space.</exception>
    /// <exception cref="ConfigurationException">
    /// The file is missing, is a directory, cannot be read, is larger than 1 MiB, is not valid JSON, or does not
    /// describe a valid configuration. The exception lists every problem found.
    /// </exception>
    public static Configuration FromFile(string path)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(path);

        byte[] content;
        try
        {
            content = StrictJson.ReadFile(path, "a configuration file");
        }
        catch (StrictJsonException ex)
        {
            throw Refused(path, path, ex);
        }

        Configuration parsed = ParseCore(content, s_default, path, path);
        s_conf = parsed;
        return parsed;
    }

    /// <summary>
    /// Parses and validates a JSON configuration without putting it in force.
    /// </summary>
    /// <param name="json">A JSON object (at most 1 MiB once encoded as UTF-8); same rules as <see cref="FromFile(string)"/>.</param>
    /// <param name="sourceName">What to call the input in error messages, for example <c>"command line"</c>.</param>
    /// <returns>The configuration: the embedded defaults overridden by the keys present in <paramref name="json"/>.</returns>
    /// <remarks>Thread-safe. Does not change <see cref="conf"/>.</remarks>
    /// <exception cref="ArgumentNullException"><paramref name="json"/> or <paramref name="sourceName"/> is <see langword="null"/>.</exception>
    /// <exception cref="ConfigurationException">The input does not describe a valid configuration.</exception>
    public static Configuration Parse(string json, string sourceName)
    {
        ArgumentNullException.ThrowIfNull(json);
        ArgumentNullException.ThrowIfNull(sourceName);

        return ParseCore(Encoding.UTF8.GetBytes(json), s_default, null, sourceName);
    }

    /// <summary>
    /// Returns a one-line description of the values, for logs.
    /// </summary>
    /// <returns>For example <c>DriveTaskInterval=20 ms, DriveTaskTimeout=300 ms, basicSpeed=600 mm/s</c>.</returns>
    public override string ToString() =>
        Invariant($"{IntervalKey}={_driveTaskInterval} ms, {TimeoutKey}={_driveTaskTimeout} ms, {SpeedKey}={_basicSpeed} mm/s");

    /// <summary>
    /// Puts <paramref name="c"/> in force as <see cref="conf"/>, as <see cref="FromFile(string)"/> does with
    /// the configuration it read: for example one that <see cref="Parse(string, string)"/> validated, or one
    /// bound from a host's configuration (<c>Clumsy.Hosting</c>).
    /// </summary>
    /// <param name="c">The configuration.</param>
    /// <remarks>
    /// May be called from any thread; the swap is atomic. DriveTasks already running keep the configuration they
    /// started with; a running pilot's watchdog timeout follows the new one for tasks started afterwards.
    /// </remarks>
    /// <exception cref="ArgumentNullException"><paramref name="c"/> is <see langword="null"/>.</exception>
    /// <exception cref="ArgumentException"><paramref name="c"/> breaks the rule timeout &gt; interval.</exception>
    public static void Apply(Configuration c)
    {
        ArgumentNullException.ThrowIfNull(c);
        if (c._driveTaskTimeout <= c._driveTaskInterval)
        {
            throw new ArgumentException(
                Invariant($"{TimeoutKey} ({c._driveTaskTimeout}) must be greater than {IntervalKey} ({c._driveTaskInterval})."),
                nameof(c));
        }

        s_conf = c;
    }

    /// <summary>
    /// Test hook: restores <see cref="conf"/> to <see cref="Default"/>.
    /// </summary>
    internal static void ResetToDefault() => s_conf = s_default;

    private static bool IsValidInterval(int value) => value is >= MinDriveTaskInterval and <= MaxDriveTaskInterval;

    private static bool IsValidTimeout(int value) => value is >= MinDriveTaskTimeout and <= MaxDriveTaskTimeout;

    // Written so that NaN fails too.
    private static bool IsValidSpeed(double value) => value > 0 && value <= MaxBasicSpeed;

    private static string Invariant(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);

    private static Configuration LoadDefault()
    {
        using Stream? stream = typeof(Configuration).Assembly.GetManifestResourceStream(DefaultResourceName)
            ?? throw new InvalidOperationException(
                $"The embedded resource '{DefaultResourceName}' is missing from {typeof(Configuration).Assembly.FullName}.");
        using var ms = new MemoryStream();
        stream.CopyTo(ms);
        try
        {
            return ParseCore(new ReadOnlyMemory<byte>(ms.GetBuffer(), 0, (int)ms.Length), null, null, "embedded resource " + DefaultResourceName);
        }
        catch (ConfigurationException ex)
        {
            throw new InvalidOperationException("The embedded default configuration is invalid. " + ex.Message, ex);
        }
    }

    /// <summary>The strict JSON layer's refusal as a configuration problem of the whole input.</summary>
    private static ConfigurationException Refused(string? filePath, string sourceName, StrictJsonException ex) =>
        new(filePath, sourceName, [new(string.Empty, ex.Describe(inlineLocation: true) + ".")], ex.InnerException ?? ex);

    /// <summary>Parses, merges over <paramref name="baseline"/> (or requires every key when it is null) and validates.</summary>
    private static Configuration ParseCore(ReadOnlyMemory<byte> utf8, Configuration? baseline, string? filePath, string sourceName)
    {
        var problems = new List<ConfigurationProblem>();
        ConfigurationException Refuse(Exception? inner = null) => new(filePath, sourceName, problems, inner);

        JsonDocument document;
        try
        {
            // A configuration has no string values: a string is reported as the wrong type, against its key.
            document = StrictJson.Parse(utf8, filePath is null ? "input" : "file", $"a JSON object such as {{\"{IntervalKey}\": 20}}", checkStringValues: false);
        }
        catch (StrictJsonException ex)
        {
            throw Refused(filePath, sourceName, ex);
        }

        using (document)
        {
            JsonElement root = document.RootElement;
            if (root.ValueKind != JsonValueKind.Object)
            {
                problems.Add(new(string.Empty, Invariant(
                    $"the JSON root must be an object such as {{\"{IntervalKey}\": 20}}, but it is {DescribeKind(root)}.")));
                throw Refuse();
            }

            Dictionary<string, StrictJsonPropertyProblem> keyProblems = StrictJson.CheckProperties(root, s_knownKeys).ToDictionary(p => p.Name, StringComparer.Ordinal);
            int? interval = null;
            int? timeout = null;
            double? speed = null;
            bool intervalBad = false, timeoutBad = false;
            var reported = new HashSet<string>(StringComparer.Ordinal);

            foreach (JsonProperty property in root.EnumerateObject())
            {
                string key = property.Name;
                if (keyProblems.TryGetValue(key, out StrictJsonPropertyProblem? keyProblem))
                {
                    if (reported.Add(key))
                    {
                        problems.Add(new(key, keyProblem.Unknown
                            ? DescribeUnknownKey(keyProblem)
                            : Invariant($"the key appears {keyProblem.Count} times; each key may appear only once.")));
                    }

                    intervalBad |= key == IntervalKey;
                    timeoutBad |= key == TimeoutKey;
                    continue;
                }

                string? problem;
                switch (key)
                {
                    case IntervalKey:
                        problem = ReadInt(property.Value, IntervalRange, IsValidInterval, out int i);
                        if (problem is null)
                        {
                            interval = i;
                        }
                        else
                        {
                            intervalBad = true;
                        }

                        break;

                    case TimeoutKey:
                        problem = ReadInt(property.Value, TimeoutRange, IsValidTimeout, out int t);
                        if (problem is null)
                        {
                            timeout = t;
                        }
                        else
                        {
                            timeoutBad = true;
                        }

                        break;

                    default:
                        problem = ReadSpeed(property.Value, out double s);
                        if (problem is null)
                        {
                            speed = s;
                        }

                        break;
                }

                if (problem is not null)
                {
                    problems.Add(new(key, problem));
                }
            }

            if (baseline is null)
            {
                foreach (string key in s_knownKeys)
                {
                    if (!root.TryGetProperty(key, out _))
                    {
                        problems.Add(new(key, "the key is missing; the embedded defaults must define every key."));
                    }
                }
            }

            // The cross-field rule is checked on the merged values, once both are individually valid.
            int? mergedInterval = interval ?? baseline?._driveTaskInterval;
            int? mergedTimeout = timeout ?? baseline?._driveTaskTimeout;
            if (!intervalBad && !timeoutBad && mergedInterval is int mi && mergedTimeout is int mt && mt <= mi)
            {
                string timeoutText = timeout.HasValue ? Invariant($"{mt}") : Invariant($"{mt} (the default)");
                string intervalText = interval.HasValue ? Invariant($"{mi}") : Invariant($"{mi}, the default");
                problems.Add(new(TimeoutKey, Invariant(
                    $"{timeoutText} must be greater than {IntervalKey} ({intervalText}); allowed {mi + 1}–{MaxDriveTaskTimeout} ms (integer).")));
            }

            if (problems.Count > 0)
            {
                throw Refuse();
            }

            return new Configuration(
                interval ?? baseline!._driveTaskInterval,
                timeout ?? baseline!._driveTaskTimeout,
                speed ?? baseline!._basicSpeed);
        }
    }

    private static string? ReadInt(JsonElement value, string range, Func<int, bool> isValid, out int result)
    {
        result = 0;
        if (value.ValueKind != JsonValueKind.Number)
        {
            return Invariant($"expected a number but got {DescribeKind(value)}; {range}.");
        }

        string raw = Shorten(value.GetRawText());
        if (value.TryGetInt32(out int exact))
        {
            result = exact;
        }
        else if (value.TryGetDecimal(out decimal d))
        {
            // Written with a fraction or exponent, such as 20.5, 20.0 or 2e1: accept only whole numbers.
            if (d != decimal.Truncate(d))
            {
                return Invariant($"{raw} is not an integer; {range}.");
            }

            if (d is < int.MinValue or > int.MaxValue)
            {
                return Invariant($"{raw} is out of range; {range}.");
            }

            result = (int)d;
        }
        else if (value.TryGetDouble(out double dbl) && Math.Abs(dbl) < 1)
        {
            // Too small for decimal, e.g. 1e-400.
            return dbl == 0
                ? Invariant($"{raw} is out of range; {range}.")
                : Invariant($"{raw} is not an integer; {range}.");
        }
        else
        {
            // Too large for decimal (and therefore for int), e.g. 1e40 or 1e400.
            return Invariant($"{raw} is out of range; {range}.");
        }

        return isValid(result) ? null : Invariant($"{raw} is out of range; {range}.");
    }

    private static string? ReadSpeed(JsonElement value, out double result)
    {
        result = 0;
        if (value.ValueKind != JsonValueKind.Number)
        {
            return Invariant($"expected a number but got {DescribeKind(value)}; {SpeedRange}.");
        }

        // TryGetDouble fails for numbers that overflow double, such as 1e400.
        if (!value.TryGetDouble(out result) || !IsValidSpeed(result))
        {
            return Invariant($"{Shorten(value.GetRawText())} is out of range; {SpeedRange}.");
        }

        return null;
    }

    private static string DescribeUnknownKey(StrictJsonPropertyProblem p)
    {
        string hint = p.Suggestion is null ? string.Empty : $" Did you mean '{p.Suggestion}'?";
        return $"{(p.Name.Length == 0 ? "unknown key \"\"" : "unknown key")}; the known keys are {string.Join(", ", s_knownKeys)} (names are case-sensitive).{hint}";
    }

    private static string DescribeKind(JsonElement value) => value.ValueKind switch
    {
        JsonValueKind.Object => "an object " + Shorten(value.GetRawText()),
        JsonValueKind.Array => "an array " + Shorten(value.GetRawText()),
        JsonValueKind.String => "a string " + Shorten(value.GetRawText()),
        JsonValueKind.Number => "a number " + Shorten(value.GetRawText()),
        JsonValueKind.True or JsonValueKind.False => "a boolean " + value.GetRawText(),
        JsonValueKind.Null => "null",
        _ => value.ValueKind.ToString(),
    };

    private static string Shorten(string text)
    {
        const int Limit = 40;
        return text.Length <= Limit ? text : string.Concat(text.AsSpan(0, Limit), "…");
    }
}
