using System.Text.Encodings.Web;
using System.Text.Json;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Writes <c>run.jsonl</c>: one JSON object per control tick, in order — mission time, row, action,
/// phase, true pose, measured pose, commanded speed and angle, actual speed and angle, tick lateness.
/// </summary>
/// <remarks>
/// Keys: <c>timeMs</c> (ms since the mission start), <c>row</c>, <c>action</c>, <c>phase</c>,
/// <c>x</c>, <c>y</c> (mm), <c>heading</c> (rad) — the true pose of the rear-axle centre —,
/// <c>measX</c>, <c>measY</c>, <c>measHeading</c> (the last pose the localisation reported),
/// <c>cmdSpeed</c> (mm/s), <c>cmdAngle</c> (rad), <c>speed</c> (actual wheel speed, mm/s),
/// <c>steering</c> (actual steering angle, rad), <c>latenessUs</c>, <c>xtrack</c> (signed distance of the
/// true pose from the planned path, mm, positive left of the direction of travel; see
/// <see cref="PlannedPath"/>). Values are rounded to µm, µrad and ns; the same run gives the same bytes.
/// </remarks>
internal static class RunLog
{
    /// <summary>Writes the samples to <paramref name="path"/>, replacing the file.</summary>
    /// <param name="path">The file.</param>
    /// <param name="samples">The tick samples, in order.</param>
    /// <param name="crossTrack">Each sample's cross-track error, mm.</param>
    public static void Write(string path, IReadOnlyList<TickSample> samples, IReadOnlyList<double> crossTrack)
    {
        using var stream = new FileStream(path, FileMode.Create, FileAccess.Write, FileShare.Read, 1 << 16);
        var options = new JsonWriterOptions { Indented = false, Encoder = JavaScriptEncoder.UnsafeRelaxedJsonEscaping, SkipValidation = false };
        using var writer = new Utf8JsonWriter(stream, options);
        for (int i = 0; i < samples.Count; i++)
        {
            TickSample s = samples[i];
            writer.WriteStartObject();
            writer.WriteNumber("timeMs", Math.Round(s.TimeNs / 1e6, 6));
            writer.WriteNumber("row", s.Row);
            writer.WriteNumber("action", s.Action);
            writer.WriteString("phase", s.Phase);
            writer.WriteNumber("x", Math.Round(s.State.X, 3));
            writer.WriteNumber("y", Math.Round(s.State.Y, 3));
            writer.WriteNumber("heading", Math.Round(s.State.Heading, 6));
            writer.WriteNumber("measX", Math.Round(s.Measured.X, 3));
            writer.WriteNumber("measY", Math.Round(s.Measured.Y, 3));
            writer.WriteNumber("measHeading", Math.Round(s.Measured.Heading, 6));
            writer.WriteNumber("cmdSpeed", Math.Round(s.State.CommandedSpeed, 3));
            writer.WriteNumber("cmdAngle", Math.Round(s.State.CommandedAngle, 6));
            writer.WriteNumber("speed", Math.Round(s.State.Speed, 3));
            writer.WriteNumber("steering", Math.Round(s.State.SteeringAngle, 6));
            writer.WriteNumber("latenessUs", Math.Round(s.LatenessNs / 1e3, 3));
            writer.WriteNumber("xtrack", Math.Round(crossTrack[i], 3));
            writer.WriteEndObject();
            writer.Flush();
            stream.WriteByte((byte)'\n');
            writer.Reset();
        }
    }
}
