using System.Text.Json;

namespace Clumsy.Dashboard.Tests;

/// <summary><c>--replay</c>: a finished run's run.jsonl, scrubbed on the page.</summary>
public sealed class ReplayTests
{
    /// <summary>Today's records, a later format's (a header, <c>record</c>, <c>readX</c>), and lines that are not ticks.</summary>
    private static string WriteLog()
    {
        string path = Path.Combine(Path.GetTempPath(), "clumsy-replay-" + Guid.NewGuid().ToString("N") + ".jsonl");
        File.WriteAllLines(path,
        [
            """{"record":"header","mission":"test","seed":1}""",
            """{"timeMs":0,"row":0,"action":0,"phase":"line","x":0,"y":0,"heading":0,"measX":0,"measY":0,"cmdSpeed":0,"cmdAngle":0,"speed":0,"steering":0,"latenessUs":0,"xtrack":0}""",
            """{"timeMs":1000,"row":0,"action":0,"phase":"line","x":500,"y":0,"heading":0,"measX":498,"measY":0,"cmdSpeed":600,"cmdAngle":0,"speed":500,"steering":0,"latenessUs":0,"xtrack":0}""",
            "not json at all",
            """{"record":"tick","timeMs":2000,"row":1,"action":0,"phase":"line","x":1200,"y":100,"heading":0.1,"readX":1199,"readY":100,"cmdSpeed":700,"cmdAngle":0.05,"speed":650,"steering":0.04}""",
            """{"record":"summary","rows":2}""",
            "",
        ]);
        return path;
    }

    [Fact]
    public void A_log_is_read_tolerantly_and_scrubbed()
    {
        string path = WriteLog();
        try
        {
            RunLogReplay replay = RunLogReplay.Load(path);
            Assert.Equal(3, replay.SampleCount);
            Assert.Equal(3, replay.SkippedLines);
            Assert.Equal(TimeSpan.FromSeconds(2), replay.Duration);
            Assert.False(replay.Playing);
            Assert.Equal(0, replay.Capture().X);

            replay.Seek(TimeSpan.FromSeconds(1.5));
            VehicleFrame f = replay.Capture();
            Assert.Equal(500, f.X);
            Assert.Equal(600, f.CommandedSpeed);
            Assert.Equal(["Running", "Waiting"], f.Rows.Select(r => r.State));

            replay.Seek(TimeSpan.FromSeconds(99));
            f = replay.Capture();
            Assert.Equal(1200, f.X);
            Assert.Equal(650, f.Speed);
            Assert.Equal(0.05, f.CommandedSteeringAngle);
            Assert.Equal(["Done", "Running"], f.Rows.Select(r => r.State));
            Assert.True(replay.CaptureScene().Paths.Single().Points.Count >= 3);
        }
        finally
        {
            File.Delete(path);
        }
    }

    [Fact]
    public void A_file_without_ticks_is_refused()
    {
        string path = Path.GetTempFileName();
        try
        {
            File.WriteAllText(path, "{\"record\":\"header\"}\n");
            Assert.Throws<InvalidDataException>(() => RunLogReplay.Load(path));
        }
        finally
        {
            File.Delete(path);
        }
    }

    [Fact]
    public async Task The_page_gets_the_timeline_and_seeks_it()
    {
        string path = WriteLog();
        try
        {
            await using DashboardServer server = await Support.StartAsync();
            using HttpClient client = Support.Client(server);
            RunLogReplay replay = RunLogReplay.Load(path);
            server.Add(replay);
            server.SetTimeline(replay);
            server.UpdateNow();
            JsonElement timeline = (await Support.GetJsonAsync(client, "api/state")).GetProperty("timeline");
            Assert.Equal(2, timeline.GetProperty("duration").GetDouble());
            Assert.Equal(0, timeline.GetProperty("t").GetDouble());

            using (var request = new HttpRequestMessage(HttpMethod.Post, "api/timeline/seek?t=1.25"))
            {
                request.Headers.Add("X-Clumsy-Request", "1");
                using HttpResponseMessage response = await client.SendAsync(request);
                Assert.Equal(200, (int)response.StatusCode);
            }

            server.UpdateNow();
            JsonElement state = await Support.GetJsonAsync(client, "api/state");
            Assert.Equal(1.25, state.GetProperty("timeline").GetProperty("t").GetDouble());
            Assert.Equal(500, state.GetProperty("vehicles")[0].GetProperty("x").GetDouble());
            Assert.Equal(409, (await Support.PostAsync(client, "replay", "estop")).Status); // nothing to stop in a replay
        }
        finally
        {
            File.Delete(path);
        }
    }
}
