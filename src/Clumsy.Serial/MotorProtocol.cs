using System.Globalization;
using System.Text;

namespace Clumsy.Serial;

/// <summary>
/// The line protocol between Clumsy and a serial motor controller (<c>docs/serial-protocol.md</c>):
/// one ASCII line per frame, <c>BODY*HH\n</c>, where <c>HH</c> is the XOR of the bytes of
/// <c>BODY</c> in two hex digits (as in NMEA 0183).
/// </summary>
/// <remarks>Every member is a pure function or a constant; any thread may call them.</remarks>
public static class MotorProtocol
{
    /// <summary>The largest drive-wheel speed a set-point carries, mm/s (either direction).</summary>
    public const int MaxSpeed = 10_000;

    /// <summary>The largest steering angle a set-point carries, milliradians (either side; a little more than π rad).</summary>
    public const int MaxAngleMrad = 3_142;

    /// <summary>The largest sequence number; the next one is 0.</summary>
    public const int MaxSequence = 65_535;

    /// <summary>The shortest controller timeout a <c>T</c> frame may set, ms.</summary>
    public const int MinTimeoutMs = 10;

    /// <summary>The longest controller timeout a <c>T</c> frame may set, ms.</summary>
    public const int MaxTimeoutMs = 60_000;

    /// <summary>The controller timeout before any <c>T</c> frame, ms.</summary>
    public const int DefaultTimeoutMs = 100;

    /// <summary>The longest line, in bytes without its <c>\n</c>; a longer one is refused whole.</summary>
    public const int MaxLineLength = 80;

    /// <summary>The reply reason for a line that does not end in <c>*HH</c> or whose fields do not parse.</summary>
    public const string ErrorSyntax = "syntax";

    /// <summary>The reply reason for a checksum that does not match the body.</summary>
    public const string ErrorChecksum = "checksum";

    /// <summary>The reply reason for a value out of its range.</summary>
    public const string ErrorRange = "range";

    /// <summary>The reply reason for a line longer than <see cref="MaxLineLength"/>.</summary>
    public const string ErrorLength = "length";

    /// <summary>The reply reason for a frame letter the controller does not know.</summary>
    public const string ErrorUnknown = "unknown";

    /// <summary>The XOR of the bytes of <paramref name="body"/> (everything before the <c>*</c>).</summary>
    /// <param name="body">The frame's body, ASCII.</param>
    /// <returns>The checksum, 0 – 255.</returns>
    public static int Checksum(ReadOnlySpan<char> body)
    {
        int ck = 0;
        foreach (char c in body)
        {
            ck ^= c & 0xFF;
        }

        return ck;
    }

    /// <summary>Writes a frame as its line, checksum and <c>\n</c> included.</summary>
    /// <param name="frame">The frame; its values must be in range.</param>
    /// <returns>The line, e.g. <c>S 12 600 -35*2B\n</c>.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A value of <paramref name="frame"/> is out of its range.</exception>
    public static string Format(MotorFrame frame)
    {
        RequireRange(frame.Sequence, 0, MaxSequence, "sequence number", nameof(frame));
        string body = frame.Kind switch
        {
            MotorFrameKind.SetPoint => Body('S', frame.Sequence, RequireRange(frame.Speed, -MaxSpeed, MaxSpeed, "speed (mm/s)", nameof(frame)), RequireRange(frame.AngleMrad, -MaxAngleMrad, MaxAngleMrad, "angle (mrad)", nameof(frame))),
            MotorFrameKind.Zero => Body('Z', frame.Sequence),
            MotorFrameKind.KeepAlive => Body('K', frame.Sequence),
            MotorFrameKind.SetTimeout => Body('T', frame.Sequence, RequireRange(frame.TimeoutMs, MinTimeoutMs, MaxTimeoutMs, "timeout (ms)", nameof(frame))),
            _ => throw new ArgumentOutOfRangeException(nameof(frame), frame.Kind, "Unknown frame kind."),
        };
        return Seal(body);
    }

    /// <summary>
    /// Reads one line (without its <c>\n</c>; a trailing <c>\r</c> is allowed) as a host frame, checking
    /// its checksum, its syntax and its ranges.
    /// </summary>
    /// <param name="line">The line.</param>
    /// <param name="frame">The frame, when the line is one.</param>
    /// <param name="error">Otherwise the reason, one of the <c>Error…</c> constants.</param>
    /// <param name="sequence">The sequence number when it could be read (a frame with a good checksum), else -1.</param>
    /// <returns>Whether the line is a valid frame.</returns>
    public static bool TryParse(ReadOnlySpan<char> line, out MotorFrame frame, out string? error, out int sequence)
    {
        frame = default;
        sequence = -1;
        if (!TryOpen(line, out ReadOnlySpan<char> body, out error))
        {
            return false;
        }

        Span<Range> parts = stackalloc Range[5];
        int n = body.Split(parts, ' ');
        if (n < 2 || body[parts[0]].Length != 1 || !TryInt(body[parts[1]], out int seq))
        {
            error = ErrorSyntax;
            return false;
        }

        if (seq < 0 || seq > MaxSequence)
        {
            error = ErrorRange;
            return false;
        }

        sequence = seq;
        char kind = body[parts[0]][0];
        int expected = kind switch { 'S' => 4, 'T' => 3, 'Z' or 'K' => 2, _ => 0 };
        if (expected == 0)
        {
            error = ErrorUnknown;
            return false;
        }

        if (n != expected)
        {
            error = ErrorSyntax;
            return false;
        }

        switch (kind)
        {
            case 'S':
                if (!TryInt(body[parts[2]], out int speed) || !TryInt(body[parts[3]], out int angle))
                {
                    error = ErrorSyntax;
                    return false;
                }

                if (Math.Abs((long)speed) > MaxSpeed || Math.Abs((long)angle) > MaxAngleMrad)
                {
                    error = ErrorRange;
                    return false;
                }

                frame = new MotorFrame(MotorFrameKind.SetPoint, seq, speed, angle);
                return true;
            case 'T':
                if (!TryInt(body[parts[2]], out int ms))
                {
                    error = ErrorSyntax;
                    return false;
                }

                if (ms < MinTimeoutMs || ms > MaxTimeoutMs)
                {
                    error = ErrorRange;
                    return false;
                }

                frame = new MotorFrame(MotorFrameKind.SetTimeout, seq, TimeoutMs: ms);
                return true;
            case 'Z':
                frame = new MotorFrame(MotorFrameKind.Zero, seq);
                return true;
            default:
                frame = new MotorFrame(MotorFrameKind.KeepAlive, seq);
                return true;
        }
    }

    /// <summary>The controller's acknowledgement of a valid frame: <c>A seq</c>.</summary>
    internal static string FormatAck(int sequence) => Seal(string.Create(CultureInfo.InvariantCulture, $"A {sequence}"));

    /// <summary>The controller's refusal of a line: <c>E seq reason</c>, <c>-</c> for a sequence it could not read.</summary>
    internal static string FormatError(int sequence, string reason) =>
        Seal(string.Create(CultureInfo.InvariantCulture, $"E {(sequence < 0 ? "-" : sequence.ToString(CultureInfo.InvariantCulture))} {reason}"));

    /// <summary>The controller stopped the motor on its own: <c>X reason</c>.</summary>
    internal static string FormatStopped(string reason) => Seal($"X {reason}");

    /// <summary>Reads a controller reply: its letter, its sequence (-1 if none) and its reason (E, X).</summary>
    internal static bool TryParseReply(ReadOnlySpan<char> line, out char kind, out int sequence, out string? reason)
    {
        kind = '\0';
        sequence = -1;
        reason = null;
        if (!TryOpen(line, out ReadOnlySpan<char> body, out _))
        {
            return false;
        }

        Span<Range> parts = stackalloc Range[4];
        int n = body.Split(parts, ' ');
        if (n < 2 || body[parts[0]].Length != 1)
        {
            return false;
        }

        kind = body[parts[0]][0];
        switch (kind)
        {
            case 'A' when n == 2:
                return TryInt(body[parts[1]], out sequence);
            case 'E' when n == 3:
                if (body[parts[1]] is not "-" && !TryInt(body[parts[1]], out sequence))
                {
                    return false;
                }

                reason = body[parts[2]].ToString();
                return true;
            case 'X' when n == 2:
                reason = body[parts[1]].ToString();
                return true;
            default:
                return false;
        }
    }

    /// <summary>Adds <c>*HH\n</c> to a body.</summary>
    internal static string Seal(string body) => string.Create(CultureInfo.InvariantCulture, $"{body}*{Checksum(body):X2}\n");

    /// <summary>Checks a line's form and checksum and returns its body.</summary>
    internal static bool TryOpen(ReadOnlySpan<char> line, out ReadOnlySpan<char> body, out string? error)
    {
        body = default;
        error = null;
        if (line.EndsWith("\r"))
        {
            line = line[..^1];
        }

        if (line.Length > MaxLineLength)
        {
            error = ErrorLength;
            return false;
        }

        int star = line.LastIndexOf('*');
        if (star < 0 || star != line.Length - 3 || !int.TryParse(line[(star + 1)..], NumberStyles.AllowHexSpecifier, CultureInfo.InvariantCulture, out int ck))
        {
            error = ErrorSyntax;
            return false;
        }

        body = line[..star];
        foreach (char c in body)
        {
            if (c < 0x20 || c > 0x7E)
            {
                error = ErrorSyntax;
                return false;
            }
        }

        if (Checksum(body) != ck)
        {
            error = ErrorChecksum;
            return false;
        }

        return true;
    }

    /// <summary>A decimal integer: an optional '-', then 1 – 9 digits; nothing else.</summary>
    internal static bool TryInt(ReadOnlySpan<char> s, out int value)
    {
        value = 0;
        ReadOnlySpan<char> digits = s.StartsWith("-") ? s[1..] : s;
        if (digits.Length is 0 or > 9)
        {
            return false;
        }

        foreach (char c in digits)
        {
            if (c is < '0' or > '9')
            {
                return false;
            }
        }

        return int.TryParse(s, NumberStyles.AllowLeadingSign, CultureInfo.InvariantCulture, out value);
    }

    private static string Body(char kind, params ReadOnlySpan<int> fields)
    {
        var sb = new StringBuilder(24).Append(kind);
        foreach (int f in fields)
        {
            sb.Append(' ').Append(f.ToString(CultureInfo.InvariantCulture));
        }

        return sb.ToString();
    }

    private static int RequireRange(int value, int min, int max, string what, string paramName) =>
        value >= min && value <= max
            ? value
            : throw new ArgumentOutOfRangeException(paramName, value, $"The {what} must be between {min} and {max}.");
}
